// The four plots of a run (speeds, pressures, slip, road type), with uPlot. Used live (rows from the
// WebSocket, redrawn on animation frames) and for stored runs (columns from /trace, with an overlay).
import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";

export interface SeriesSpec {
  channel: string;
  label: string;
  color: string;
  scale: number; // display = SI value × scale
  dash?: number[];
}

export interface PlotSpec {
  id: string;
  title: string;
  unit: string;
  series: SeriesSpec[];
  range?: [number, number];
}

export const PLOTS: PlotSpec[] = [
  {
    id: "speed",
    title: "Speeds",
    unit: "km/h",
    series: [
      { channel: "belt_speed_mps", label: "belt", color: "#5aa9ff", scale: 3.6 },
      { channel: "wheel_speed_mps", label: "wheel", color: "#ff6b8b", scale: 3.6 },
      { channel: "belt_speed_est_mps", label: "estimated", color: "#ffd166", scale: 3.6, dash: [6, 4] },
    ],
  },
  {
    id: "pressure",
    title: "Pressures",
    unit: "bar",
    series: [
      { channel: "pressure_cmd_pa", label: "command", color: "#ffd166", scale: 1e-5 },
      { channel: "pressure_caliper_pa", label: "caliper", color: "#ff6b8b", scale: 1e-5 },
      { channel: "pressure_meas_pa", label: "measured", color: "#5aa9ff", scale: 1e-5 },
    ],
  },
  {
    id: "slip",
    title: "Slip",
    unit: "",
    series: [
      { channel: "slip", label: "slip", color: "#5aa9ff", scale: 1 },
      { channel: "slip_ref", label: "s_ref", color: "#ffd166", scale: 1, dash: [6, 4] },
      { channel: "slip_peak", label: "s*", color: "#7bd88f", scale: 1, dash: [2, 3] },
    ],
  },
  {
    id: "road",
    title: "Road type and adhesion",
    unit: "",
    series: [
      { channel: "road_type", label: "road type", color: "#c792ea", scale: 1 },
      { channel: "mu", label: "µ", color: "#7bd88f", scale: 1 },
      { channel: "mu_est", label: "µ̂", color: "#ffd166", scale: 1, dash: [6, 4] },
    ],
  },
];

/** Every channel the plots need, time first (for /trace?channels=). */
export const PLOT_CHANNELS: string[] = ["t_s", ...PLOTS.flatMap((p) => p.series.map((s) => s.channel))];

const AXIS = {
  stroke: "#9aa6b8",
  grid: { stroke: "#263040", width: 1 },
  ticks: { stroke: "#263040", width: 1 },
  font: "11px system-ui, sans-serif",
};

function fmt(v: number | null, digits = 3): string {
  if (v === null || v === undefined || !Number.isFinite(v)) return "–";
  return v.toFixed(digits);
}

/** One grid of four plots. `data` is a map channel → values (SI); overlay runs are drawn dashed/faded. */
export class PlotGrid {
  root: HTMLElement;
  plots: { spec: PlotSpec; u: uPlot | null; el: HTMLElement }[] = [];
  private sync = uPlot.sync("plots-" + Math.random().toString(36).slice(2));
  private ro: ResizeObserver;
  private overlayLabel: string | null = null;

  constructor(root: HTMLElement) {
    this.root = root;
    root.classList.add("plot-grid");
    for (const spec of PLOTS) {
      const el = document.createElement("div");
      el.className = "plot";
      el.dataset.plot = spec.id;
      const h = document.createElement("div");
      h.className = "plot-title";
      h.textContent = spec.unit ? `${spec.title} (${spec.unit})` : spec.title;
      el.appendChild(h);
      const body = document.createElement("div");
      body.className = "plot-body";
      el.appendChild(body);
      root.appendChild(el);
      this.plots.push({ spec, u: null, el: body });
    }
    this.ro = new ResizeObserver(() => this.resize());
    this.ro.observe(root);
  }

  private size(el: HTMLElement): { width: number; height: number } {
    const w = Math.max(200, Math.floor(el.clientWidth));
    return { width: w, height: Math.max(150, Math.min(260, Math.floor(w * 0.42))) };
  }

  resize(): void {
    for (const p of this.plots) if (p.u) p.u.setSize(this.size(p.el));
  }

  private build(overlay: string | null): void {
    for (const p of this.plots) {
      p.u?.destroy();
      p.el.innerHTML = "";
      const series: uPlot.Series[] = [{ label: "t (s)", value: (_u, v) => fmt(v, 3) }];
      for (const s of p.spec.series)
        series.push({ label: s.label, stroke: s.color, width: 1.5, dash: s.dash, spanGaps: true, value: (_u, v) => fmt(v) });
      if (overlay)
        for (const s of p.spec.series)
          series.push({
            label: `${s.label} ②`,
            stroke: s.color + "88",
            width: 1,
            dash: [3, 3],
            spanGaps: true,
            value: (_u, v) => fmt(v),
          });
      const opts: uPlot.Options = {
        ...this.size(p.el),
        series,
        cursor: { sync: { key: this.sync.key }, drag: { x: true, y: false } },
        legend: { live: true },
        hooks: {
          // With the cursor off the plot, the legend shows the newest values.
          draw: [
            (u) => {
              const n = u.data[0]?.length ?? 0;
              if (n > 0 && !(u.cursor.left !== undefined && u.cursor.left >= 0)) u.setLegend({ idx: n - 1 });
            },
          ],
        },
        scales: { x: { time: false }, y: p.spec.range ? { range: p.spec.range } : {} },
        axes: [
          { ...AXIS, label: "time (s)", labelSize: 18, labelFont: AXIS.font },
          { ...AXIS, size: 48 },
        ],
      };
      p.u = new uPlot(opts, [[]], p.el);
    }
    this.overlayLabel = overlay;
  }

  /** Draws columns (SI values keyed by channel), with an optional second run overlaid. */
  setColumns(main: Record<string, ArrayLike<number>>, overlay?: { label: string; cols: Record<string, ArrayLike<number>> }): void {
    const ol = overlay ? overlay.label : null;
    if (this.plots[0].u === null || ol !== this.overlayLabel) this.build(ol);
    for (const p of this.plots) {
      const mainData = toAligned(main, p.spec);
      let data: uPlot.AlignedData = mainData;
      if (overlay) data = uPlot.join([mainData, toAligned(overlay.cols, p.spec)]);
      p.u!.setData(data);
    }
  }

  /** Sets the time axis of every plot to [min, max] s (the live view scrolls with the bench time). */
  setTimeRange(min: number, max: number): void {
    if (!(max > min)) return;
    for (const p of this.plots) p.u?.setScale("x", { min, max });
  }

  /** Number of points in the first plot (for the page's own status and the tests). */
  points(): number {
    const u = this.plots[0].u;
    return u ? (u.data[0]?.length ?? 0) : 0;
  }

  destroy(): void {
    this.ro.disconnect();
    for (const p of this.plots) p.u?.destroy();
  }
}

function toAligned(cols: Record<string, ArrayLike<number>>, spec: PlotSpec): uPlot.AlignedData {
  const t = cols["t_s"] ?? [];
  const out: (number | null)[][] = [Array.from(t)];
  for (const s of spec.series) {
    const c = cols[s.channel];
    if (!c) {
      out.push(new Array(t.length).fill(null));
      continue;
    }
    const a = new Array<number | null>(c.length);
    for (let i = 0; i < c.length; i++) {
      const v = c[i];
      a[i] = v === null || !Number.isFinite(v) ? null : v * s.scale;
    }
    out.push(a);
  }
  return out as uPlot.AlignedData;
}

/**
 * The live store: rows appended from the WebSocket, bounded to `maxPoints` per series (when full,
 * every other point is dropped, so the whole run stays in view at half the density).
 */
export class LiveStore {
  channels: string[] = [];
  cols: Record<string, number[]> = {};
  maxPoints: number;
  runId: string | null = null;
  version = 0;

  constructor(maxPoints = 5000) {
    this.maxPoints = maxPoints;
  }

  reset(runId: string | null, channels: string[]): void {
    this.runId = runId;
    this.channels = channels.slice();
    this.cols = {};
    for (const c of channels) this.cols[c] = [];
    this.version++;
  }

  append(rows: number[][]): void {
    if (rows.length === 0) return;
    const names = this.channels;
    for (const row of rows) {
      for (let j = 0; j < names.length; j++) this.cols[names[j]].push(row[j]);
    }
    const n = this.length();
    if (n > this.maxPoints) {
      for (const c of names) {
        const a = this.cols[c];
        const b: number[] = [];
        for (let i = 0; i < a.length; i += 2) b.push(a[i]);
        // keep the newest row exactly
        if ((a.length - 1) % 2 !== 0) b.push(a[a.length - 1]);
        this.cols[c] = b;
      }
    }
    this.version++;
  }

  length(): number {
    const t = this.cols["t_s"];
    return t ? t.length : 0;
  }

  last(channel: string): number | null {
    const a = this.cols[channel];
    return a && a.length > 0 ? a[a.length - 1] : null;
  }
}
