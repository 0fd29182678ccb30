// A plain textarea with a line-number gutter and error/warning markers on the lines the validator names.
import type { Problem } from "./api";

const LINE_PX = 20;

export class CodeEditor {
  readonly root: HTMLElement;
  readonly textarea: HTMLTextAreaElement;
  private gutter: HTMLElement;
  private marks: HTMLElement;
  private problems: Problem[] = [];
  private lines = 0;
  onChange: (text: string) => void = () => {};

  constructor(root: HTMLElement) {
    this.root = root;
    root.classList.add("code");
    this.gutter = document.createElement("div");
    this.gutter.className = "code-gutter";
    this.gutter.setAttribute("aria-hidden", "true");
    const wrap = document.createElement("div");
    wrap.className = "code-wrap";
    this.marks = document.createElement("div");
    this.marks.className = "code-marks";
    this.marks.setAttribute("aria-hidden", "true");
    this.textarea = document.createElement("textarea");
    this.textarea.className = "code-text";
    this.textarea.spellcheck = false;
    this.textarea.wrap = "off";
    this.textarea.setAttribute("autocapitalize", "off");
    this.textarea.setAttribute("autocomplete", "off");
    this.textarea.setAttribute("aria-label", "scenario text (TOML)");
    this.textarea.id = "scenario-text";
    wrap.append(this.marks, this.textarea);
    root.append(this.gutter, wrap);
    this.textarea.addEventListener("input", () => {
      this.renderGutter();
      this.onChange(this.textarea.value);
    });
    this.textarea.addEventListener("scroll", () => this.syncScroll());
    this.textarea.addEventListener("keydown", (e) => {
      if (e.key === "Tab" && !e.shiftKey && !e.ctrlKey && !e.metaKey) {
        e.preventDefault();
        const ta = this.textarea;
        const s = ta.selectionStart;
        ta.setRangeText("  ", s, ta.selectionEnd, "end");
        ta.dispatchEvent(new Event("input"));
      }
    });
    this.renderGutter();
  }

  get value(): string {
    return this.textarea.value;
  }

  set value(text: string) {
    this.textarea.value = text;
    this.textarea.scrollTop = 0;
    this.renderGutter();
  }

  setProblems(problems: Problem[]): void {
    this.problems = problems;
    this.renderGutter(true);
  }

  /** Puts the caret at line:col (1-based) and scrolls it into view. */
  goTo(line: number, col: number): void {
    const text = this.textarea.value;
    let pos = 0;
    for (let l = 1; l < line && pos >= 0; l++) {
      const nl = text.indexOf("\n", pos);
      if (nl < 0) break;
      pos = nl + 1;
    }
    pos += Math.max(0, col - 1);
    this.textarea.focus();
    this.textarea.setSelectionRange(pos, pos);
    const top = (line - 1) * LINE_PX;
    const ta = this.textarea;
    if (top < ta.scrollTop || top > ta.scrollTop + ta.clientHeight - 2 * LINE_PX) ta.scrollTop = Math.max(0, top - ta.clientHeight / 3);
    this.syncScroll();
  }

  private renderGutter(force = false): void {
    const n = this.textarea.value.split("\n").length;
    if (n === this.lines && !force) return;
    this.lines = n;
    const sev = new Map<number, Problem>();
    for (const p of this.problems) {
      if (p.line < 1) continue;
      const prev = sev.get(p.line);
      if (!prev || (prev.severity === "warning" && p.severity === "error")) sev.set(p.line, p);
    }
    const gf = document.createDocumentFragment();
    for (let i = 1; i <= n; i++) {
      const d = document.createElement("div");
      d.textContent = String(i);
      const p = sev.get(i);
      if (p) {
        d.className = p.severity === "error" ? "mark-error" : "mark-warning";
        d.title = p.message;
        d.dataset.line = String(i);
      }
      gf.append(d);
    }
    this.gutter.replaceChildren(gf);
    const mf = document.createDocumentFragment();
    for (const [line, p] of sev) {
      const m = document.createElement("div");
      m.className = "line-mark " + (p.severity === "error" ? "error" : "warning");
      m.style.top = `${(line - 1) * LINE_PX}px`;
      m.dataset.line = String(line);
      mf.append(m);
    }
    this.marks.replaceChildren(mf);
    this.syncScroll();
  }

  private syncScroll(): void {
    const y = this.textarea.scrollTop;
    this.gutter.scrollTop = y;
    this.marks.style.transform = `translate(${-this.textarea.scrollLeft}px, ${-y}px)`;
  }
}
