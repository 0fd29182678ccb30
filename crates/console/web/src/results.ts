// Results: the runs under --data, each with its summary, its plots from /trace, downloads, and the
// overlay of a second run.
import { api, withToken, type RunListItem, type Trace } from "./api";
import { PLOT_CHANNELS, PlotGrid } from "./plots";
import { $, errMsg, fmtNum, h, setError } from "./ui";

type Cols = Record<string, number[]>;

function traceCols(t: Trace): Cols {
  const out: Cols = {};
  t.channels.forEach((c, i) => (out[c] = t.columns[i] ?? []));
  return out;
}

export class Results {
  private runs: RunListItem[] = [];
  private selected: string | null = null;
  private overlay: string | null = null;
  private plots: PlotGrid | null = null;
  private cache = new Map<string, Cols>();
  private visible = false;
  private pendingDraw = false;
  private mainCols: Cols | null = null;
  private overlayCols: Cols | null = null;

  constructor() {
    $("#btn-runs-refresh").addEventListener("click", () => this.refresh());
    $("#overlay-select").addEventListener("change", () => {
      const v = ($("#overlay-select") as HTMLSelectElement).value;
      this.overlay = v || null;
      this.loadOverlay();
    });
  }

  onTab(tab: string): void {
    this.visible = tab === "results";
    if (this.visible) {
      this.plots?.resize();
      if (this.pendingDraw) this.draw();
    }
  }

  async refresh(): Promise<void> {
    const box = $("#results-error");
    try {
      this.runs = await api<RunListItem[]>("/api/runs");
      setError(box, null);
    } catch (e) {
      setError(box, "Runs: " + errMsg(e));
      return;
    }
    const body = $("#runs-body");
    body.replaceChildren();
    if (this.runs.length === 0) body.append(h("tr", {}, h("td", { colspan: 3, class: "muted", text: "No runs yet: start a test." })));
    for (const r of this.runs) {
      const tr = h(
        "tr",
        { "data-run-id": r.id, class: r.id === this.selected ? "selected" : "", tabindex: 0 },
        h("td", {}, h("div", { class: "run-name", text: r.name || r.id }), h("div", { class: "muted small mono", text: r.id })),
        h("td", {}, h("span", { class: `badge status-${r.status}`, "data-state": r.status, text: r.status })),
        h("td", { class: "mono num", text: fmtNum(r.stopping_distance_m ?? null, 2) }),
      );
      tr.addEventListener("click", () => this.select(r.id));
      tr.addEventListener("keydown", (e) => e.key === "Enter" && this.select(r.id));
      body.append(tr);
    }
    const ov = $("#overlay-select") as HTMLSelectElement;
    ov.replaceChildren(h("option", { value: "", text: "none" }));
    for (const r of this.runs) if (r.id !== this.selected) ov.append(h("option", { value: r.id, text: r.id }));
    ov.value = this.overlay && this.overlay !== this.selected && this.runs.some((r) => r.id === this.overlay) ? this.overlay : "";
    // Nothing chosen yet: show the newest run.
    if (this.selected === null && this.runs.length > 0) {
      await this.select(this.runs[0].id);
      return;
    }
    // A run that was still running when first read: read it again now that it may have ended.
    if (this.selected && this.runs.some((r) => r.id === this.selected)) {
      const r = this.runs.find((x) => x.id === this.selected)!;
      const shown = $("#summary").dataset.status;
      if (shown && shown !== r.status) {
        this.cache.delete(r.id);
        await this.select(r.id);
      }
    }
  }

  private async trace(id: string): Promise<Cols> {
    const c = this.cache.get(id);
    if (c) return c;
    const t = await api<Trace>(`/api/runs/${encodeURIComponent(id)}/trace?channels=${PLOT_CHANNELS.join(",")}&max_points=4000`);
    const cols = traceCols(t);
    this.cache.set(id, cols);
    return cols;
  }

  async select(id: string): Promise<void> {
    this.selected = id;
    for (const tr of Array.from(document.querySelectorAll<HTMLElement>("#runs-body tr"))) tr.classList.toggle("selected", tr.dataset.runId === id);
    $("#result-title").textContent = id;
    const box = $("#results-error");
    const sum = $("#summary");
    const dl = $("#downloads");
    try {
      const r = await api<{ id: string; summary: Record<string, any>; files: string[] }>(`/api/runs/${encodeURIComponent(id)}`);
      if (this.selected !== id) return;
      sum.dataset.status = String(r.summary?.status ?? "");
      sum.dataset.runId = id;
      sum.replaceChildren(renderSummary(r.summary ?? {}));
      dl.replaceChildren(
        ...r.files.map((f) =>
          h("a", { class: "btn small", href: withToken(`/api/runs/${encodeURIComponent(id)}/files/${encodeURIComponent(f)}`), download: f, text: "⤓ " + f }),
        ),
      );
      setError(box, null);
    } catch (e) {
      setError(box, `Run ${id}: ${errMsg(e)}`);
      return;
    }
    const ov = $("#overlay-select") as HTMLSelectElement;
    ov.replaceChildren(h("option", { value: "", text: "none" }));
    for (const r of this.runs) if (r.id !== id) ov.append(h("option", { value: r.id, text: r.id }));
    if (this.overlay === id) this.overlay = null;
    ov.value = this.overlay ?? "";
    try {
      this.mainCols = await this.trace(id);
      if (this.selected !== id) return;
      this.draw();
    } catch (e) {
      setError(box, `Trace of ${id}: ${errMsg(e)}`);
    }
  }

  private async loadOverlay(): Promise<void> {
    this.overlayCols = null;
    if (this.overlay) {
      try {
        this.overlayCols = await this.trace(this.overlay);
      } catch (e) {
        setError($("#results-error"), `Trace of ${this.overlay}: ${errMsg(e)}`);
      }
    }
    this.draw();
  }

  private draw(): void {
    if (!this.mainCols) return;
    if (!this.visible) {
      this.pendingDraw = true;
      return;
    }
    this.pendingDraw = false;
    if (!this.plots) this.plots = new PlotGrid($("#result-plots"));
    const ov = this.overlay && this.overlayCols ? { label: this.overlay, cols: this.overlayCols } : undefined;
    $("#overlay-note").textContent = ov ? `② dashed, faded: ${ov.label}` : "";
    this.plots.setColumns(this.mainCols, ov);
    const el = $("#result-plots");
    el.dataset.points = String(this.plots.points());
    el.dataset.runId = this.selected ?? "";
    el.dataset.overlay = ov ? ov.label : "";
  }
}

const LABELS: Record<string, string> = {
  status: "status",
  reason: "reason",
  at_s: "ended at (s)",
  scenario: "scenario",
  controller: "controller",
  initial_speed_mps: "initial speed (km/h)",
  final_speed_mps: "final speed (km/h)",
  stopping_distance_m: "stopping distance (m)",
  stopping_time_s: "stopping time (s)",
  mean_deceleration_mps2: "mean deceleration (m/s²)",
  adhesion_utilization: "adhesion utilisation",
  adhesion_utilization_r13h: "adhesion utilisation, R13-H window",
  wheel_lock_time_s: "wheel lock time (s)",
  max_slip_above_cutout: "max slip above cut-out",
  road_type_accuracy: "road type accuracy",
  pressure_cycles_per_s: "pressure cycles (1/s)",
  belt_speed_estimate_rmse_mps: "belt speed estimate, RMS error (km/h)",
  mu_estimate_rmse: "µ estimate, RMS error",
  abs_window_s: "ABS window (s)",
  fault_time_s: "fault at (s)",
  brake_application_s: "brake applied at (s)",
  longest_lock_s: "longest wheel lock (s)",
  wheel_lock_time_raw_s: "wheel lock time, raw (s)",
  wheel_locked_above_cutout: "wheel locked above cut-out",
  simulated_time_s: "simulated time (s)",
};

/** A summary value as shown: speeds in km/h and pressures in bar, as on the plots. */
function shownValue(k: string, v: unknown): unknown {
  if (typeof v !== "number") return v;
  if (k.endsWith("_mps")) return v * 3.6;
  if (k.endsWith("_pa")) return v * 1e-5;
  return v;
}

const UNITS: [string, string][] = [
  ["_mps2", "m/s²"],
  ["_mps", "km/h"],
  ["_pa", "bar"],
  ["_per_s", "1/s"],
  ["_s", "s"],
  ["_m", "m"],
  ["_n", "N"],
];

/** `wheel_lock_time_raw_s` → "wheel lock time raw (s)". */
function label(k: string): string {
  for (const [suf, unit] of UNITS) if (k.endsWith(suf)) return `${k.slice(0, -suf.length).replace(/_/g, " ")} (${unit})`;
  return k.replace(/_/g, " ");
}

function renderSummary(s: Record<string, any>): HTMLElement {
  const wrap = h("div", { class: "summary-grid" });
  const keys = Object.keys(s).filter((k) => s[k] === null || typeof s[k] !== "object");
  const order = Object.keys(LABELS);
  const rank = (k: string) => (order.indexOf(k) >= 0 ? order.indexOf(k) : order.length);
  keys.sort((a, b) => rank(a) - rank(b) || a.localeCompare(b));
  const half = Math.ceil(keys.length / 2);
  for (const part of [keys.slice(0, half), keys.slice(half)]) {
    const tbl = h("table", { class: "summary" });
    const tb = h("tbody");
    for (const k of part)
      tb.append(
        h("tr", { "data-key": k, "data-value": String(s[k]) }, h("th", { text: LABELS[k] ?? label(k) }), h("td", { class: "mono", text: fmtNum(shownValue(k, s[k])) })),
      );
    tbl.append(tb);
    wrap.append(tbl);
  }
  if (Array.isArray(s.segments) && s.segments.length) {
    const seg = h("table", { class: "summary segments" });
    wrap.append(h("h3", { class: "span", text: "segments" }));
    seg.append(
      h("thead", {}, h("tr", {}, ...["segment", "class", "from (s)", "slip p10", "p50", "p90", "µ/µ*", "road type ok"].map((t) => h("th", { text: t })))),
    );
    const sb = h("tbody");
    for (const g of s.segments)
      sb.append(
        h(
          "tr",
          {},
          h("td", { text: g.road ?? String(g.index) }),
          h("td", { text: g.road_class ?? "–" }),
          ...[g.from_s, g.slip_p10, g.slip_p50, g.slip_p90, g.mu_utilization, g.road_type_accuracy].map((v) => h("td", { class: "mono", text: fmtNum(v) })),
        ),
      );
    seg.append(sb);
    wrap.append(seg);
  }
  const warnings = s.warnings;
  if (Array.isArray(warnings) && warnings.length) {
    wrap.append(h("h3", { class: "span", text: "warnings" }));
    const ul = h("ul", { class: "warnings span" });
    for (const w of warnings) ul.append(h("li", { text: typeof w === "string" ? w : JSON.stringify(w) }));
    wrap.append(ul);
  }
  const timing = s.timing;
  if (timing && typeof timing === "object" && Object.keys(timing).length) {
    wrap.append(h("h3", { class: "span", text: "timing" }));
    const dl = h("dl", { class: "kv timing span" });
    for (const [k, v] of Object.entries(timing as Record<string, unknown>))
      dl.append(h("dt", { text: label(k).replace(/ \(us\)$/, " (µs)").replace(/ us$/, " (µs)") }), h("dd", { class: "mono", text: v !== null && typeof v === "object" ? JSON.stringify(v) : fmtNum(v) }));
    wrap.append(dl);
  }
  return wrap;
}
