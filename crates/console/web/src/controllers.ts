// Controllers: pick a kind and one of its .fis files, choose two inputs, draw the control surface
// (the grid `absbench fis surface` evaluates) as a heat map or a 3-D mesh on a canvas.
import { api, type Info } from "./api";
import { $, errMsg, h, setError } from "./ui";

interface FisIo {
  name: string;
  range: [number, number];
}
interface Fis {
  role: string;
  name: string;
  inputs: FisIo[];
  outputs: FisIo[];
}
interface Kind {
  kind: string;
  description?: string;
  fis: Fis[];
}
interface Surface {
  x_name: string;
  y_name: string;
  z_name: string;
  x: number[];
  y: number[];
  z: number[][];
}

/** A perceptual dark-to-bright map (blue → teal → yellow), t in [0, 1]. */
function color(t: number): string {
  const stops = [
    [0.0, 24, 28, 70],
    [0.25, 40, 80, 160],
    [0.5, 30, 160, 160],
    [0.75, 140, 205, 90],
    [1.0, 250, 230, 80],
  ];
  t = Math.min(1, Math.max(0, Number.isFinite(t) ? t : 0));
  for (let i = 1; i < stops.length; i++) {
    if (t <= stops[i][0]) {
      const a = stops[i - 1];
      const b = stops[i];
      const f = (t - a[0]) / (b[0] - a[0]);
      return `rgb(${Math.round(a[1] + f * (b[1] - a[1]))},${Math.round(a[2] + f * (b[2] - a[2]))},${Math.round(a[3] + f * (b[3] - a[3]))})`;
    }
  }
  return "rgb(250,230,80)";
}

function tickFmt(v: number): string {
  const a = Math.abs(v);
  return a >= 100 ? v.toFixed(0) : a >= 10 ? v.toFixed(1) : a >= 1 ? v.toFixed(2) : v.toFixed(3);
}

export class Controllers {
  private kinds: Kind[] = [];
  private surface: Surface | null = null;
  private visible = false;
  private seq = 0;

  constructor(_info: Info | null) {
    $("#ctl-kind").addEventListener("change", () => this.pickKind());
    $("#ctl-fis").addEventListener("change", () => this.pickFis());
    for (const id of ["#ctl-x", "#ctl-y", "#ctl-n"]) $(id).addEventListener("change", () => this.loadSurface());
    $("#ctl-view").addEventListener("change", () => this.draw());
    new ResizeObserver(() => this.draw()).observe($("#surface").parentElement!);
  }

  onTab(tab: string): void {
    this.visible = tab === "controllers";
    if (this.visible) this.draw();
  }

  async load(): Promise<void> {
    try {
      this.kinds = await api<Kind[]>("/api/controllers");
    } catch (e) {
      setError($("#ctl-error"), "Controllers: " + errMsg(e));
      return;
    }
    const sel = $("#ctl-kind") as HTMLSelectElement;
    sel.replaceChildren(...this.kinds.map((k) => h("option", { value: k.kind, text: `${k.kind}${k.fis.length ? ` (${k.fis.length} FIS)` : ""}` })));
    const first = this.kinds.find((k) => k.fis.length > 0);
    if (first) sel.value = first.kind;
    await this.pickKind();
  }

  private kind(): Kind | undefined {
    return this.kinds.find((k) => k.kind === ($("#ctl-kind") as HTMLSelectElement).value);
  }

  private fis(): Fis | undefined {
    const k = this.kind();
    return k?.fis.find((f) => f.role === ($("#ctl-fis") as HTMLSelectElement).value);
  }

  private async pickKind(): Promise<void> {
    const k = this.kind();
    $("#ctl-desc").textContent = k?.description ?? "";
    const sel = $("#ctl-fis") as HTMLSelectElement;
    sel.replaceChildren(...(k?.fis ?? []).map((f) => h("option", { value: f.role, text: `${f.role} — ${f.name}` })));
    sel.disabled = !k || k.fis.length === 0;
    if (!k || k.fis.length === 0) {
      sel.append(h("option", { value: "", text: "this controller has no .fis file" }));
      this.surface = null;
      $("#surface-title").textContent = "Control surface";
      this.draw();
      return;
    }
    await this.pickFis();
  }

  private async pickFis(): Promise<void> {
    const f = this.fis();
    const xs = $("#ctl-x") as HTMLSelectElement;
    const ys = $("#ctl-y") as HTMLSelectElement;
    const opts = (f?.inputs ?? []).map((io, i) => ({ v: String(i), t: `${io.name} [${tickFmt(io.range[0])}, ${tickFmt(io.range[1])}]` }));
    xs.replaceChildren(...opts.map((o) => h("option", { value: o.v, text: o.t })));
    ys.replaceChildren(...opts.map((o) => h("option", { value: o.v, text: o.t })));
    xs.value = "0";
    ys.value = opts.length > 1 ? "1" : "0";
    await this.loadSurface();
  }

  private async loadSurface(): Promise<void> {
    const k = this.kind();
    const f = this.fis();
    const box = $("#ctl-error");
    if (!k || !f) return;
    const x = ($("#ctl-x") as HTMLSelectElement).value;
    const y = ($("#ctl-y") as HTMLSelectElement).value;
    const n = ($("#ctl-n") as HTMLSelectElement).value;
    if (f.inputs.length > 1 && x === y) {
      setError(box, "Choose two different inputs for x and y.");
      return;
    }
    const seq = ++this.seq;
    try {
      const s = await api<Surface>(`/api/controllers/${encodeURIComponent(k.kind)}/fis/${encodeURIComponent(f.role)}/surface?x=${x}&y=${y}&n=${n}`);
      if (seq !== this.seq) return;
      this.surface = s;
      $("#surface-title").textContent = `${k.kind} · ${f.name}: ${s.z_name} over ${s.x_name} and ${s.y_name}`;
      setError(box, null);
      this.draw();
    } catch (e) {
      setError(box, `Surface of ${f.name}: ${errMsg(e)}`);
    }
  }

  private draw(): void {
    if (!this.visible) return;
    const cv = $("#surface") as HTMLCanvasElement;
    const parent = cv.parentElement!;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(320, parent.clientWidth - 32);
    const hgt = Math.round(Math.min(620, Math.max(300, w * 0.62)));
    cv.style.width = `${w}px`;
    cv.style.height = `${hgt}px`;
    cv.width = Math.round(w * dpr);
    cv.height = Math.round(hgt * dpr);
    const g = cv.getContext("2d")!;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, hgt);
    const s = this.surface;
    cv.dataset.drawn = s ? "1" : "0";
    if (!s) {
      g.fillStyle = "#9aa6b8";
      g.font = "14px system-ui, sans-serif";
      g.fillText("No surface: pick a controller with a .fis file.", 20, 40);
      return;
    }
    let zmin = Infinity;
    let zmax = -Infinity;
    for (const row of s.z) for (const v of row) if (Number.isFinite(v)) ((zmin = Math.min(zmin, v)), (zmax = Math.max(zmax, v)));
    if (!Number.isFinite(zmin)) ((zmin = 0), (zmax = 1));
    if (zmax - zmin < 1e-12) zmax = zmin + 1;
    if (($("#ctl-view") as HTMLSelectElement).value === "mesh") this.drawMesh(g, s, w, hgt, zmin, zmax);
    else this.drawHeat(g, s, w, hgt, zmin, zmax);
  }

  /** z[j][i] is the value at (x[i], y[j]). */
  private zAt(s: Surface, i: number, j: number): number {
    return s.z[j]?.[i] ?? NaN;
  }

  private drawHeat(g: CanvasRenderingContext2D, s: Surface, w: number, hgt: number, zmin: number, zmax: number): void {
    const L = 70,
      R = 100,
      T = 16,
      B = 52;
    const pw = w - L - R;
    const ph = hgt - T - B;
    const nx = s.x.length;
    const ny = s.y.length;
    const cw = pw / nx;
    const ch = ph / ny;
    for (let j = 0; j < ny; j++)
      for (let i = 0; i < nx; i++) {
        g.fillStyle = color((this.zAt(s, i, j) - zmin) / (zmax - zmin));
        g.fillRect(L + i * cw, T + (ny - 1 - j) * ch, Math.ceil(cw) + 0.5, Math.ceil(ch) + 0.5);
      }
    g.strokeStyle = "#3a4558";
    g.strokeRect(L, T, pw, ph);
    g.fillStyle = "#c8d1de";
    g.font = "12px system-ui, sans-serif";
    g.textAlign = "center";
    for (let k = 0; k <= 4; k++) {
      const xv = s.x[0] + ((s.x[nx - 1] - s.x[0]) * k) / 4;
      g.fillText(tickFmt(xv), L + (pw * k) / 4, T + ph + 16);
    }
    g.font = "13px system-ui, sans-serif";
    g.fillText(s.x_name, L + pw / 2, T + ph + 38);
    g.textAlign = "right";
    g.font = "12px system-ui, sans-serif";
    for (let k = 0; k <= 4; k++) {
      const yv = s.y[0] + ((s.y[ny - 1] - s.y[0]) * k) / 4;
      g.fillText(tickFmt(yv), L - 6, T + ph - (ph * k) / 4 + 4);
    }
    g.save();
    g.translate(16, T + ph / 2);
    g.rotate(-Math.PI / 2);
    g.textAlign = "center";
    g.font = "13px system-ui, sans-serif";
    g.fillText(s.y_name, 0, 0);
    g.restore();
    // colour bar
    const bx = w - R + 24;
    for (let k = 0; k < ph; k++) {
      g.fillStyle = color(1 - k / ph);
      g.fillRect(bx, T + k, 16, 1.5);
    }
    g.strokeRect(bx, T, 16, ph);
    g.textAlign = "left";
    g.fillStyle = "#c8d1de";
    g.fillText(tickFmt(zmax), bx + 20, T + 10);
    g.fillText(tickFmt((zmax + zmin) / 2), bx + 20, T + ph / 2 + 4);
    g.fillText(tickFmt(zmin), bx + 20, T + ph);
    g.save();
    g.translate(w - 8, T + ph / 2);
    g.rotate(-Math.PI / 2);
    g.textAlign = "center";
    g.fillText(s.z_name, 0, 0);
    g.restore();
  }

  private drawMesh(g: CanvasRenderingContext2D, s: Surface, w: number, hgt: number, zmin: number, zmax: number): void {
    const nx = s.x.length;
    const ny = s.y.length;
    // unit cube → screen: a fixed oblique view
    const az = (-35 * Math.PI) / 180;
    const el = (28 * Math.PI) / 180;
    const proj = (u: number, v: number, z: number): [number, number, number] => {
      const x = u - 0.5;
      const y = v - 0.5;
      const zz = z - 0.5;
      const xr = x * Math.cos(az) - y * Math.sin(az);
      const yr = x * Math.sin(az) + y * Math.cos(az);
      const sx = xr;
      const sy = -(zz * Math.cos(el)) + yr * Math.sin(el);
      const depth = yr * Math.cos(el) + zz * Math.sin(el);
      return [sx, sy, depth];
    };
    const scale = Math.min(w / 1.7, hgt / 1.6);
    const cx = w / 2;
    const cy = hgt / 2 + 6;
    const P = (u: number, v: number, z: number) => {
      const [a, b, d] = proj(u, v, z);
      return [cx + a * scale, cy + b * scale * 0.9, d] as const;
    };
    const zn = (i: number, j: number) => (this.zAt(s, i, j) - zmin) / (zmax - zmin);
    const quads: { d: number; pts: (readonly [number, number, number])[]; c: number }[] = [];
    for (let j = 0; j < ny - 1; j++)
      for (let i = 0; i < nx - 1; i++) {
        const u0 = i / (nx - 1),
          u1 = (i + 1) / (nx - 1),
          v0 = j / (ny - 1),
          v1 = (j + 1) / (ny - 1);
        const z00 = zn(i, j),
          z10 = zn(i + 1, j),
          z11 = zn(i + 1, j + 1),
          z01 = zn(i, j + 1);
        const pts = [P(u0, v0, z00), P(u1, v0, z10), P(u1, v1, z11), P(u0, v1, z01)];
        quads.push({ d: (pts[0][2] + pts[1][2] + pts[2][2] + pts[3][2]) / 4, pts, c: (z00 + z10 + z11 + z01) / 4 });
      }
    quads.sort((a, b) => a.d - b.d);
    // floor box
    g.strokeStyle = "#3a4558";
    g.lineWidth = 1;
    const corner = (u: number, v: number, z: number) => P(u, v, z);
    const box = [corner(0, 0, 0), corner(1, 0, 0), corner(1, 1, 0), corner(0, 1, 0)];
    g.beginPath();
    box.forEach((p, k) => (k ? g.lineTo(p[0], p[1]) : g.moveTo(p[0], p[1])));
    g.closePath();
    g.stroke();
    for (const q of quads) {
      g.beginPath();
      q.pts.forEach((p, k) => (k ? g.lineTo(p[0], p[1]) : g.moveTo(p[0], p[1])));
      g.closePath();
      g.fillStyle = color(q.c);
      g.fill();
      g.strokeStyle = "rgba(10,14,22,0.55)";
      g.stroke();
    }
    g.fillStyle = "#c8d1de";
    g.font = "13px system-ui, sans-serif";
    g.textAlign = "center";
    const xl = P(0.5, -0.12, 0);
    g.fillText(`${s.x_name} [${tickFmt(s.x[0])} … ${tickFmt(s.x[nx - 1])}]`, xl[0], xl[1] + 14);
    const yl = P(1.12, 0.5, 0);
    g.fillText(`${s.y_name} [${tickFmt(s.y[0])} … ${tickFmt(s.y[ny - 1])}]`, yl[0] + 30, yl[1] + 14);
    g.textAlign = "left";
    g.fillText(`${s.z_name}: ${tickFmt(zmin)} … ${tickFmt(zmax)}`, 14, 22);
  }
}
