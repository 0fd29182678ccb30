// The test editor: examples and saved tests, editing, saving, and validation as the user types.
import { api, ApiError, type Example, type Info, type Problem, type Validation } from "./api";
import { CodeEditor } from "./codeedit";
import { $, errMsg, fmtNum, h, setError, toast } from "./ui";

const TEXT_KEY = "absbench.editor.text";
const NAME_KEY = "absbench.editor.name";
const DEBOUNCE_MS = 300;

export class Editor {
  code: CodeEditor;
  validation: Validation | null = null;
  /** True while the text changed since the last answer of the validator. */
  pending = false;
  private timer: number | undefined;
  private inflight: AbortController | null = null;
  private seq = 0;
  private listeners: (() => void)[] = [];
  private examples: Example[] = [];
  private info: Info | null;

  constructor(info: Info | null) {
    this.info = info;
    this.code = new CodeEditor($("#code"));
    this.code.onChange = () => {
      sessionStorage.setItem(TEXT_KEY, this.code.value);
      this.schedule();
    };
    $("#example-select").addEventListener("change", () => this.pickExample());
    $("#saved-select").addEventListener("change", () => this.pickSaved());
    $("#btn-save").addEventListener("click", () => this.save());
    $("#btn-delete").addEventListener("click", () => this.deleteSaved());
    $("#save-name").addEventListener("input", () => sessionStorage.setItem(NAME_KEY, this.name()));
    this.renderLimits();
  }

  onValidation(f: () => void): void {
    this.listeners.push(f);
  }

  private emit(): void {
    for (const f of this.listeners) f();
  }

  name(): string {
    return ($("#save-name") as HTMLInputElement).value.trim();
  }

  /** The test's name for a run: the plan's name, else the save name. */
  runName(): string {
    return this.validation?.plan?.name || this.name() || "console";
  }

  text(): string {
    return this.code.value;
  }

  /** Whether Start may be pressed, and if not why. */
  startable(): { ok: boolean; why: string } {
    if (this.code.value.trim() === "") return { ok: false, why: "pick or write a test" };
    if (this.pending || !this.validation) return { ok: false, why: "checking…" };
    if (!this.validation.ok) {
      const n = this.validation.problems.filter((p) => p.severity === "error").length;
      return { ok: false, why: `${n} error${n === 1 ? "" : "s"} in the test` };
    }
    return { ok: true, why: "" };
  }

  async load(): Promise<void> {
    const text = sessionStorage.getItem(TEXT_KEY);
    const name = sessionStorage.getItem(NAME_KEY);
    if (name) ($("#save-name") as HTMLInputElement).value = name;
    if (text) {
      this.code.value = text;
      this.schedule(0);
    }
    await Promise.allSettled([this.loadExamples(), this.loadSaved()]);
  }

  private async loadExamples(): Promise<void> {
    const sel = $("#example-select") as HTMLSelectElement;
    try {
      this.examples = await api<Example[]>("/api/examples");
      const groups = new Map<string, HTMLOptGroupElement>();
      for (const ex of this.examples) {
        const dir = ex.name.includes("/") ? ex.name.split("/")[0] : "";
        let g = groups.get(dir);
        if (!g) {
          g = h("optgroup", { label: dir || "scenarios" });
          groups.set(dir, g);
          sel.append(g);
        }
        g.append(h("option", { value: ex.name, text: ex.name.split("/").pop() + (ex.title && ex.title !== ex.name.split("/").pop() ? ` — ${ex.title}` : "") }));
      }
    } catch (e) {
      setError($("#editor-error"), "Examples: " + errMsg(e));
    }
  }

  async loadSaved(): Promise<void> {
    const sel = $("#saved-select") as HTMLSelectElement;
    try {
      const list = await api<{ name: string; modified?: string | number }[]>("/api/scenarios");
      const keep = sel.value;
      sel.replaceChildren(h("option", { value: "", text: list.length ? "choose a saved test…" : "no saved tests yet" }));
      for (const s of list) sel.append(h("option", { value: s.name, text: s.name + (s.modified ? `  (${when(s.modified)})` : "") }));
      sel.value = list.some((s) => s.name === keep) ? keep : "";
      ($("#btn-delete") as HTMLButtonElement).disabled = sel.value === "";
    } catch (e) {
      setError($("#editor-error"), "Saved tests: " + errMsg(e));
    }
  }

  private async pickExample(): Promise<void> {
    const sel = $("#example-select") as HTMLSelectElement;
    const name = sel.value;
    if (!name) return;
    ($("#saved-select") as HTMLSelectElement).value = "";
    ($("#btn-delete") as HTMLButtonElement).disabled = true;
    try {
      const ex = await api<{ name: string; text: string }>(`/api/examples/${name.split("/").map(encodeURIComponent).join("/")}`);
      this.setText(ex.text, name.split("/").pop()!);
      const meta = this.examples.find((e) => e.name === name);
      $("#example-desc").textContent = meta?.description ?? "";
      $("#editor-title").textContent = `Example ${name}`;
      setError($("#editor-error"), null);
    } catch (e) {
      setError($("#editor-error"), `Example ${name}: ${errMsg(e)}`);
    }
  }

  private async pickSaved(): Promise<void> {
    const sel = $("#saved-select") as HTMLSelectElement;
    const name = sel.value;
    ($("#btn-delete") as HTMLButtonElement).disabled = name === "";
    if (!name) return;
    ($("#example-select") as HTMLSelectElement).value = "";
    try {
      const s = await api<{ name: string; text: string }>(`/api/scenarios/${encodeURIComponent(name)}`);
      this.setText(s.text, name);
      $("#example-desc").textContent = "";
      $("#editor-title").textContent = `Saved test ${name}`;
      setError($("#editor-error"), null);
    } catch (e) {
      setError($("#editor-error"), `Saved test ${name}: ${errMsg(e)}`);
    }
  }

  setText(text: string, name: string): void {
    this.code.value = text;
    ($("#save-name") as HTMLInputElement).value = name;
    sessionStorage.setItem(TEXT_KEY, text);
    sessionStorage.setItem(NAME_KEY, name);
    this.schedule(0);
  }

  private async save(): Promise<void> {
    const name = this.name();
    const box = $("#editor-error");
    if (!/^[A-Za-z0-9][A-Za-z0-9_.-]{0,79}$/.test(name) || name.includes("..")) {
      setError(box, "Name: letters, digits, '_', '.', '-' (up to 80, starting with a letter or digit, no '..')");
      return;
    }
    try {
      await api(`/api/scenarios/${encodeURIComponent(name)}`, { method: "PUT", body: { text: this.code.value } });
      setError(box, null);
      toast(`Saved ${name}`, "ok");
      await this.loadSaved();
      ($("#saved-select") as HTMLSelectElement).value = name;
      ($("#btn-delete") as HTMLButtonElement).disabled = false;
    } catch (e) {
      if (e instanceof ApiError && e.body && Array.isArray(e.body.problems)) this.showProblems(e.body.problems);
      setError(box, `Not saved: ${errMsg(e)}`);
    }
  }

  private async deleteSaved(): Promise<void> {
    const sel = $("#saved-select") as HTMLSelectElement;
    const name = sel.value;
    if (!name || !confirm(`Delete the saved test ${name}?`)) return;
    try {
      await api(`/api/scenarios/${encodeURIComponent(name)}`, { method: "DELETE" });
      toast(`Deleted ${name}`, "ok");
      await this.loadSaved();
    } catch (e) {
      setError($("#editor-error"), `Not deleted: ${errMsg(e)}`);
    }
  }

  private schedule(delay = DEBOUNCE_MS): void {
    this.pending = true;
    this.setState("checking", "checking…");
    this.emit();
    window.clearTimeout(this.timer);
    this.timer = window.setTimeout(() => this.validate(), delay);
  }

  private async validate(): Promise<void> {
    this.inflight?.abort();
    const ctl = new AbortController();
    this.inflight = ctl;
    const seq = ++this.seq;
    const text = this.code.value;
    try {
      const v = await api<Validation>("/api/scenarios/validate", { method: "POST", body: { text }, signal: ctl.signal });
      if (seq !== this.seq) return;
      this.validation = v;
      this.pending = false;
      this.showProblems(v.problems);
      this.renderPlan();
      const errors = v.problems.filter((p) => p.severity === "error").length;
      const warnings = v.problems.length - errors;
      if (v.ok) this.setState("ok", warnings ? `valid · ${warnings} warning${warnings === 1 ? "" : "s"}` : "valid");
      else this.setState("error", `${errors} error${errors === 1 ? "" : "s"}`);
    } catch (e) {
      if ((e as Error).name === "AbortError" || seq !== this.seq) return;
      this.validation = null;
      this.pending = false;
      this.setState("error", "not checked");
      this.showProblems([]);
      setError($("#editor-error"), "Check failed: " + errMsg(e));
    }
    this.emit();
  }

  private setState(state: string, text: string): void {
    const b = $("#validate-state");
    b.dataset.state = state;
    b.textContent = text;
  }

  showProblems(problems: Problem[]): void {
    this.code.setProblems(problems);
    const ul = $("#problems");
    ul.replaceChildren();
    if (problems.length === 0) {
      ul.append(h("li", { class: "ok", text: this.code.value.trim() ? "No problems: the test is within the bench's ranges." : "Pick an example or type a scenario." }));
      return;
    }
    for (const p of problems) {
      const where = p.line > 0 ? `${p.line}:${p.col}` : "–";
      const li = h(
        "li",
        { class: `problem ${p.severity}`, "data-line": p.line, "data-col": p.col },
        h("span", { class: "where mono", text: where }),
        h("span", { class: "sev", text: p.severity }),
        h("span", { class: "msg", text: p.message }),
      );
      if (p.line > 0) {
        li.tabIndex = 0;
        li.title = "go to the line";
        li.addEventListener("click", () => this.code.goTo(p.line, Math.max(1, p.col)));
      }
      ul.append(li);
    }
  }

  private renderPlan(): void {
    const dl = $("#plan");
    dl.replaceChildren();
    const p = this.validation?.plan;
    if (!p) {
      dl.append(h("dt", { text: "–" }), h("dd", { text: "no plan while the test has errors" }));
      $("#run-scenario").textContent = "–";
      return;
    }
    const rows: [string, string][] = [
      ["name", p.name],
      ["controller", p.controller],
      ["duration", `${fmtNum(p.duration_s)} s`],
      ["control period", `${fmtNum(p.control_period_s * 1000)} ms`],
    ];
    for (const [k, v] of rows) dl.append(h("dt", { text: k }), h("dd", { text: v }));
    $("#run-scenario").textContent = p.name;
  }

  private renderLimits(): void {
    const dl = $("#limits");
    dl.replaceChildren();
    const lim = this.info?.limits;
    if (!lim || Object.keys(lim).length === 0) {
      dl.append(h("dt", { text: "–" }), h("dd", { text: this.info ? "the bench gives no ranges" : "unknown (server not reachable)" }));
      return;
    }
    for (const [k, v] of Object.entries(lim).sort(([a], [b]) => prettyKey(a).localeCompare(prettyKey(b))))
      dl.append(h("dt", { text: prettyKey(k) }), h("dd", { class: "mono", text: prettyLimit(k, v) }));
  }
}

/** A modification time (seconds since 1970, or a text) as a short local date and time. */
function when(m: string | number): string {
  const d = typeof m === "number" ? new Date(m * 1000) : new Date(m);
  if (Number.isNaN(d.getTime())) return String(m);
  const p = (x: number) => String(x).padStart(2, "0");
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}`;
}

/** The bench's ranges as an operator names them (the unit goes with the value). */
const LIMIT_LABELS: Record<string, string> = {
  max_belt_speed_mps: "belt speed, at most",
  initial_speed_mps: "initial speed, by default",
  pressure_pa: "brake pressure",
  normal_load_n: "normal load",
  normal_load_rate_n_per_s: "normal load rate",
  camber_rad: "camber angle",
  camber_rate_rad_per_s: "camber rate",
  slip_angle_rad: "slip angle",
  slip_angle_rate_rad_per_s: "slip angle rate",
  lateral_position_m: "lateral position",
  lateral_rate_m_per_s: "lateral rate",
  valve_max_voltage_v: "valve voltage, at most",
  valve_pressure_per_volt_pa_per_v: "valve gain (pressure per volt)",
  dt_s: "simulation time step",
  bench_dt_s: "bench time step",
  sensor_period_s: "sensor period",
  rolling_radius_m: "rolling radius",
};

/** `max_speed_mps` → "max speed" (the unit goes with the value). */
function prettyKey(k: string): string {
  if (k in LIMIT_LABELS) return LIMIT_LABELS[k];
  return k.replace(/_(pa_per_v|rad_per_s|n_per_s|m_per_s|mps2|v|mps|pa|s|m|n|nm|rad|kg|hz)$/, "").replace(/_/g, " ");
}

function unitOf(k: string): [number, string] {
  if (k.endsWith("_pa_per_v")) return [1e-5, "bar/V"];
  if (k.endsWith("_v")) return [1, "V"];
  if (k.endsWith("_rad_per_s")) return [180 / Math.PI, "°/s"];
  if (k.endsWith("_n_per_s")) return [1, "N/s"];
  if (k.endsWith("_m_per_s")) return [1, "m/s"];
  if (k.endsWith("_mps")) return [3.6, "km/h"];
  if (k.endsWith("_pa")) return [1e-5, "bar"];
  if (k.endsWith("_rad")) return [180 / Math.PI, "°"];
  if (k.endsWith("period_s") || k === "dt_s" || k.endsWith("_dt_s")) return [1000, "ms"];
  if (k.endsWith("_s")) return [1, "s"];
  if (k.endsWith("_m")) return [1, "m"];
  if (k.endsWith("_n")) return [1, "N"];
  if (k.endsWith("_nm")) return [1, "N·m"];
  if (k.endsWith("_hz")) return [1, "Hz"];
  return [1, ""];
}

function prettyLimit(k: string, v: unknown): string {
  const [f, u] = unitOf(k);
  const one = (x: unknown) => (typeof x === "number" ? String(Number((x * f).toPrecision(4))) : fmtNum(x));
  if (Array.isArray(v) && v.length === 2) return `${one(v[0])} … ${one(v[1])} ${u}`.trim();
  if (v && typeof v === "object") {
    const o = v as Record<string, unknown>;
    if ("min" in o || "max" in o) return `${one(o.min)} … ${one(o.max)} ${u}`.trim();
    return JSON.stringify(v);
  }
  return `${one(v)} ${u}`.trim();
}
