// Small DOM helpers and the page's error reporting (errors are shown, never swallowed).

export function $(sel: string, root: ParentNode = document): HTMLElement {
  const e = root.querySelector(sel);
  if (!e) throw new Error(`page element ${sel} is missing`);
  return e as HTMLElement;
}

export function h<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attrs: Record<string, string | number | boolean | undefined> = {},
  ...children: (Node | string | null | undefined)[]
): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === false) continue;
    if (k === "class") e.className = String(v);
    else if (k === "text") e.textContent = String(v);
    else e.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

/** Shows `msg` in a panel's error box (empty hides it). */
export function setError(box: HTMLElement, msg: string | null): void {
  if (msg) {
    box.textContent = msg;
    box.hidden = false;
  } else {
    box.textContent = "";
    box.hidden = true;
  }
}

/** A short notice in the corner (errors stay until closed, the others fade). */
export function toast(msg: string, kind: "error" | "warn" | "info" | "ok" = "error"): void {
  const area = document.getElementById("toasts");
  if (!area) return;
  const t = h("div", { class: `toast ${kind}`, role: kind === "error" ? "alert" : "status" }, h("span", { text: msg }));
  const close = h("button", { class: "toast-close", "aria-label": "close", text: "×" });
  close.addEventListener("click", () => t.remove());
  t.append(close);
  area.append(t);
  while (area.children.length > 5) area.firstElementChild?.remove();
  if (kind === "info" || kind === "ok") setTimeout(() => t.remove(), 4000);
}

export function errMsg(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

export function fmtNum(v: unknown, digits = 3): string {
  if (v === null || v === undefined) return "–";
  if (typeof v === "number") {
    if (!Number.isFinite(v)) return String(v);
    if (Number.isInteger(v) && Math.abs(v) < 1e6) return String(v);
    const a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(3);
    return v.toFixed(digits);
  }
  if (typeof v === "boolean") return v ? "yes" : "no";
  return String(v);
}

export function fmtClock(s: number | null | undefined): string {
  if (s === null || s === undefined || !Number.isFinite(s)) return "–";
  return s.toFixed(2) + " s";
}
