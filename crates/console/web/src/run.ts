// The run panel: the control lease, Start and Stop, the live WebSocket (hello, backlog, rows, status,
// end), the four processes and the supervisor, and the live plots redrawn on animation frames.
import { api, ApiError, wsUrl, type RunInfo } from "./api";
import type { Editor } from "./editor";
import { LiveStore, PlotGrid } from "./plots";
import { $, errMsg, fmtClock, fmtNum, h, toast } from "./ui";

const LEASE_KEY = "absbench.lease";
const CLIENT_KEY = "absbench.client";
const RENEW_MS = 3000;
const SUMMARY_KEYS: [string, string, number, string][] = [
  // key, label, display factor, unit
  ["stopping_distance_m", "stopping distance", 1, "m"],
  ["stopping_time_s", "stopping time", 1, "s"],
  ["mean_deceleration_mps2", "mean deceleration", 1, "m/s²"],
  ["adhesion_utilization", "adhesion utilisation", 1, ""],
  ["adhesion_utilization_r13h", "adhesion utilisation (R13-H)", 1, ""],
  ["wheel_lock_time_s", "wheel lock time", 1, "s"],
  ["max_slip_above_cutout", "max slip above cut-out", 1, ""],
  ["road_type_accuracy", "road type accuracy", 1, ""],
  ["pressure_cycles_per_s", "pressure cycles", 1, "1/s"],
  ["belt_speed_estimate_rmse_mps", "v̂ RMSE", 3.6, "km/h"],
];

type ControlState = "mine" | "other" | "free" | "unknown";

interface StatusMsg {
  t_s?: number;
  processes?: Record<string, string>;
  supervisor?: { state: string; faults: { kind: string; at_s: number; message: string }[] };
  frames_lost?: number;
  overruns?: number;
}

export class RunPanel {
  private editor: Editor;
  private goLive: () => void;
  private onRunEnded: () => void;
  private lease: string | null = sessionStorage.getItem(LEASE_KEY);
  private control: ControlState = "unknown";
  private heldByServer = false;
  private renewTimer: number | undefined;
  private ws: WebSocket | null = null;
  private wsRetry = 0;
  run: RunInfo | null = null;
  private lastStatus: StatusMsg | null = null;
  store = new LiveStore(5000);
  private plots: PlotGrid;
  private drawn = -1;
  private lastDrawMs = 0;
  private lastRowsMs = 0;
  private liveVisible = false;
  private starting = false;
  private stopping = false;
  frames = 0;

  constructor(editor: Editor, goLive: () => void, onRunEnded: () => void) {
    this.editor = editor;
    this.goLive = goLive;
    this.onRunEnded = onRunEnded;
    this.plots = new PlotGrid($("#live-plots"));
    editor.onValidation(() => this.renderButtons());
    $("#btn-control").addEventListener("click", () => (this.control === "mine" ? this.release() : this.take(true)));
    $("#btn-start").addEventListener("click", () => this.startRun());
    $("#btn-stop").addEventListener("click", () => this.stopRun());
    window.addEventListener("keydown", (e) => {
      if (e.key === "Escape" && !($("#btn-stop") as HTMLButtonElement).disabled) this.stopRun();
    });
    // A hidden tab's timers are throttled by the browser: renew at once when it is shown again.
    document.addEventListener("visibilitychange", () => {
      if (document.visibilityState === "visible" && this.lease) this.take(false);
    });
    const mode = sessionStorage.getItem("absbench.mode");
    if (mode) ($("#run-mode") as HTMLSelectElement).value = mode;
    $("#run-mode").addEventListener("change", () => sessionStorage.setItem("absbench.mode", ($("#run-mode") as HTMLSelectElement).value));
    const frame = () => {
      this.draw();
      requestAnimationFrame(frame);
    };
    requestAnimationFrame(frame);
    this.renderButtons();
  }

  async start(): Promise<void> {
    this.connect();
    if (this.lease) await this.take(false);
    else this.setControl(this.heldByServer ? "other" : "free");
  }

  onTab(tab: string): void {
    this.liveVisible = tab === "live";
    if (this.liveVisible) {
      this.plots.resize();
      this.drawn = -1;
    }
  }

  // ---- control lease ----

  private clientName(): string {
    let n = sessionStorage.getItem(CLIENT_KEY);
    if (!n) {
      n = "console " + Math.random().toString(36).slice(2, 6);
      sessionStorage.setItem(CLIENT_KEY, n);
    }
    return n;
  }

  /** Takes (or renews) the lease; `byUser` shows a refusal as a notice. */
  private async take(byUser: boolean): Promise<boolean> {
    try {
      const body: Record<string, string> = { name: this.clientName() };
      if (this.lease) body.lease = this.lease;
      const r = await api<{ lease: string; expires_s: number }>("/api/control", { method: "POST", body });
      this.lease = r.lease;
      sessionStorage.setItem(LEASE_KEY, r.lease);
      this.setControl("mine");
      window.clearTimeout(this.renewTimer);
      this.renewTimer = window.setTimeout(() => this.take(false), RENEW_MS);
      return true;
    } catch (e) {
      if (e instanceof ApiError && e.status === 409) {
        const had = this.control === "mine";
        this.dropLease();
        this.setControl("other", e.message);
        if (had) toast("Control lost: " + e.message);
        else if (byUser) toast(e.message, "warn");
      } else {
        // The server did not answer: keep the lease and try again (it lapses on the server after 10 s).
        toast("Control: " + errMsg(e));
        if (this.lease) {
          window.clearTimeout(this.renewTimer);
          this.renewTimer = window.setTimeout(() => this.take(false), RENEW_MS);
        }
      }
      return false;
    }
  }

  private async release(): Promise<void> {
    const lease = this.lease;
    if (!lease) return;
    try {
      await api("/api/control", { method: "DELETE", headers: { "X-Absbench-Lease": lease } });
      this.dropLease();
      this.setControl("free");
    } catch (e) {
      toast("Release: " + errMsg(e));
    }
  }

  private dropLease(): void {
    window.clearTimeout(this.renewTimer);
    this.lease = null;
    sessionStorage.removeItem(LEASE_KEY);
  }

  private setControl(state: ControlState, detail?: string): void {
    this.control = state;
    const el = $("#control-state");
    el.dataset.state = state;
    el.title = detail ?? "";
    el.textContent =
      state === "mine" ? "you control the bench" : state === "other" ? "watching: controlled by another console" : state === "free" ? "watching · nobody controls the bench" : "…";
    const b = $("#btn-control") as HTMLButtonElement;
    b.textContent = state === "mine" ? "Release control" : "Take control";
    this.renderButtons();
  }

  // ---- start / stop ----

  private renderButtons(): void {
    const start = $("#btn-start") as HTMLButtonElement;
    const stop = $("#btn-stop") as HTMLButtonElement;
    const live = this.run !== null && !isEnded(this.run.status);
    const ed = this.editor.startable();
    let why = "";
    if (live) why = "a run is live";
    else if (this.control !== "mine") why = this.control === "other" ? "another console controls the bench" : "take control to start";
    else if (!ed.ok) why = ed.why;
    else if (this.starting) why = "starting…";
    start.disabled = why !== "";
    $("#start-why").textContent = why;
    stop.disabled = !live || this.control !== "mine" || this.stopping;
    stop.title = live && this.control !== "mine" ? "only the console in control can stop (take control first)" : "stop now: the bench goes fail-safe (Esc)";
  }

  private async startRun(): Promise<void> {
    if (!this.lease) return;
    this.starting = true;
    this.renderButtons();
    const mode = ($("#run-mode") as HTMLSelectElement).value;
    try {
      const r = await api<{ id: string }>("/api/runs", {
        method: "POST",
        headers: { "X-Absbench-Lease": this.lease },
        body: { text: this.editor.text(), name: this.editor.runName(), mode },
      });
      toast(`Started ${r.id}`, "ok");
      $("#end-box").hidden = true;
      this.goLive();
    } catch (e) {
      if (e instanceof ApiError && e.body && Array.isArray(e.body.problems) && e.body.problems.length) this.editor.showProblems(e.body.problems);
      toast("Not started: " + errMsg(e));
      if (e instanceof ApiError && (e.status === 403 || e.status === 409) && /lease|control/i.test(e.message)) await this.take(false);
    } finally {
      this.starting = false;
      this.renderButtons();
    }
  }

  private async stopRun(): Promise<void> {
    if (!this.run || !this.lease) return;
    this.stopping = true;
    this.renderButtons();
    try {
      await api(`/api/runs/${encodeURIComponent(this.run.id)}/stop`, { method: "POST", headers: { "X-Absbench-Lease": this.lease } });
      $("#run-status").textContent = "stopping…";
    } catch (e) {
      toast("STOP refused: " + errMsg(e));
      this.stopping = false;
    }
    this.renderButtons();
  }

  // ---- live connection ----

  private connect(): void {
    const setConn = (state: string, text: string) => {
      const c = $("#conn");
      c.dataset.state = state;
      c.textContent = text;
    };
    let ws: WebSocket;
    try {
      ws = new WebSocket(wsUrl("/api/live"));
    } catch (e) {
      setConn("down", "live: " + errMsg(e));
      return;
    }
    this.ws = ws;
    setConn("connecting", "live: connecting");
    ws.onopen = () => {
      this.wsRetry = 0;
      setConn("up", "live: connected");
    };
    ws.onmessage = (ev) => {
      let m: any;
      try {
        m = JSON.parse(String(ev.data));
      } catch {
        toast("live: a message that is not JSON");
        return;
      }
      try {
        this.onMessage(m);
      } catch (e) {
        toast(`live: cannot show a ${m?.type} message: ${errMsg(e)}`);
      }
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      const delay = Math.min(5000, 500 * 2 ** this.wsRetry++);
      setConn("down", `live: disconnected${ev.reason ? " (" + ev.reason + ")" : ""}, retrying`);
      window.setTimeout(() => this.connect(), delay);
    };
  }

  private onMessage(m: any): void {
    switch (m.type) {
      case "hello":
        this.applyControl(m.control);
        if (m.run) this.beginRun(m.run, false);
        else if (this.run && !isEnded(this.run.status)) this.run = { ...this.run, status: "ended" };
        this.renderRun();
        break;
      case "started":
        this.beginRun(m.run, true);
        break;
      case "backlog":
        if (!this.run || this.run.id !== m.run_id) {
          this.run = { id: m.run_id, name: m.run_id, mode: "", status: "running", t_end_s: 0, channels: m.channels };
        }
        this.store.reset(m.run_id, m.channels ?? this.run.channels);
        this.store.append(m.rows ?? []);
        this.renderRun();
        break;
      case "rows":
        if (this.store.runId === m.run_id) {
          this.store.append(m.rows ?? []);
          this.lastRowsMs = performance.now();
        }
        break;
      case "status":
        if (this.run && this.run.id === m.run_id) {
          this.lastStatus = m;
          this.renderStatus();
          this.renderRun();
        }
        break;
      case "end":
        this.endRun(m);
        break;
      case "control":
        this.applyControl(m);
        break;
      case "error":
        toast("live: " + (m.error ?? m.message ?? "error"));
        break;
      default:
        break;
    }
  }

  private applyControl(c: { held: boolean; since_s?: number } | undefined): void {
    if (!c) return;
    this.heldByServer = !!c.held;
    if (this.control === "mine") {
      if (!c.held) {
        // our lease lapsed on the server
        this.dropLease();
        this.setControl("free");
        toast("Control lapsed: take it again to start or stop");
      }
      return;
    }
    if (this.lease && c.held) return; // a renewal answer decides
    this.setControl(c.held ? "other" : "free");
  }

  private beginRun(run: RunInfo, fresh: boolean): void {
    const same = this.run && this.run.id === run.id;
    this.run = run;
    this.stopping = false;
    if (!same || fresh) {
      this.store.reset(run.id, run.channels);
      this.lastStatus = null;
      $("#end-box").hidden = true;
      $("#faults").replaceChildren();
      // the console in control follows its run; a watcher stays where it is (the run bar shows it)
      if (fresh && this.control === "mine") this.goLive();
    }
    this.renderStatus();
    this.renderRun();
  }

  private endRun(m: any): void {
    if (this.run && this.run.id === m.run_id) this.run = { ...this.run, status: m.status };
    this.stopping = false;
    const box = $("#end-box");
    box.replaceChildren();
    box.dataset.status = m.status;
    box.dataset.runId = m.run_id;
    box.hidden = false;
    box.append(
      h(
        "div",
        { class: "end-head" },
        h("span", { class: `badge status-${m.status}`, "data-state": m.status, text: m.status }),
        h("b", { text: ` ${m.run_id}` }),
        h("span", { class: "muted", text: m.reason ? ` · ${m.reason}` : "" }),
        h("span", { class: "muted", text: m.at_s !== undefined && m.at_s !== null ? ` · at ${fmtClock(m.at_s)}` : "" }),
      ),
    );
    const s = m.summary ?? {};
    const tbl = h("table", { class: "summary end-summary" });
    const tb = h("tbody");
    for (const [k, label, f, unit] of SUMMARY_KEYS) {
      if (!(k in s)) continue;
      const v = s[k];
      tb.append(
        h(
          "tr",
          { "data-key": k, "data-value": typeof v === "number" ? String(v) : String(v ?? "") },
          h("th", { text: label }),
          h("td", { class: "mono", text: typeof v === "number" ? fmtNum(v * f) + (unit ? " " + unit : "") : fmtNum(v) }),
        ),
      );
    }
    tbl.append(tb);
    box.append(tbl);
    const open = h("button", { class: "btn small", text: "Open in Results" });
    open.addEventListener("click", () => {
      (window as any).__absbench?.results?.select(m.run_id);
      document.querySelector<HTMLButtonElement>('.tabs [data-tab="results"]')?.click();
    });
    box.append(open);
    this.renderRun();
    this.renderStatus();
    this.onRunEnded();
  }

  // ---- rendering ----

  private renderRun(): void {
    const r = this.run;
    const status = $("#run-status");
    const fill = $("#progress-fill");
    if (!r) {
      status.textContent = "no run";
      status.dataset.status = "idle";
      $("#run-time").textContent = "–";
      fill.style.width = "0%";
    } else {
      const t = this.lastStatus?.t_s ?? this.store.last("t_s") ?? 0;
      const end = r.t_end_s || 0;
      status.dataset.status = r.status;
      status.textContent = `${r.id}${r.mode ? " · " + r.mode : ""} · ${r.status}`;
      $("#run-time").textContent = `${fmtClock(t)} / ${fmtClock(end)}`;
      fill.style.width = end > 0 ? `${Math.min(100, (100 * t) / end).toFixed(1)}%` : "0%";
      fill.dataset.status = r.status;
    }
    this.renderButtons();
  }

  private renderStatus(): void {
    const s = this.lastStatus;
    for (const el of Array.from(document.querySelectorAll<HTMLElement>("#procs .proc"))) {
      const name = el.dataset.proc!;
      const st = s?.processes?.[name] ?? (this.run && !isEnded(this.run.status) ? "starting" : "idle");
      el.dataset.state = st;
      el.querySelector("b")!.textContent = st;
    }
    const sup = $("#sup-state");
    const state = s?.supervisor?.state ?? (this.run ? "–" : "idle");
    sup.dataset.state = state;
    sup.textContent = state;
    $("#link-stats").textContent = s ? `frames lost ${s.frames_lost ?? 0} · overruns ${s.overruns ?? 0}` : "";
    const faults = $("#faults");
    faults.replaceChildren();
    for (const f of s?.supervisor?.faults ?? [])
      faults.append(h("li", { class: "fault" }, h("span", { class: "mono", text: fmtClock(f.at_s) }), h("b", { text: f.kind }), h("span", { text: f.message })));
  }

  private renderReadouts(): void {
    const rd = $("#readouts");
    const v = (c: string) => this.store.last(c);
    const items: [string, number | null, string][] = [
      ["belt", mul(v("belt_speed_mps"), 3.6), "km/h"],
      ["wheel", mul(v("wheel_speed_mps"), 3.6), "km/h"],
      ["slip", v("slip"), ""],
      ["caliper", mul(v("pressure_caliper_pa"), 1e-5), "bar"],
      ["road type", v("road_type"), ""],
    ];
    rd.replaceChildren(
      ...items.map(([l, x, u]) => h("div", { class: "readout" }, h("span", { class: "label", text: l }), h("b", { class: "mono", text: x === null ? "–" : x.toFixed(u === "" ? 3 : 1) }), h("span", { class: "muted small", text: u }))),
    );
  }

  /**
   * One animation frame. New rows: the plots get the new data. During a real-time run the time axis
   * also scrolls between two messages (the bench time goes on at 1 s per s; at most 100 ms past the
   * newest row), at up to ~30 frames/s, so the view moves smoothly although rows come ~20 times a second.
   */
  private draw(): void {
    if (!this.liveVisible) return;
    const now = performance.now();
    const live = this.run !== null && !isEnded(this.run.status);
    const scrolling = live && this.run!.mode === "realtime" && this.store.length() > 1;
    const fresh = this.store.version !== this.drawn;
    if (!fresh && !(scrolling && now - this.lastDrawMs >= 30)) return;
    this.lastDrawMs = now;
    if (fresh) {
      this.drawn = this.store.version;
      this.plots.setColumns(this.store.cols);
      const el = $("#live-plots");
      el.dataset.points = String(this.plots.points());
      el.dataset.runId = this.store.runId ?? "";
      this.renderReadouts();
      if (live) this.renderRun();
    }
    if (scrolling) {
      const t = this.store.cols["t_s"];
      const ahead = Math.min(0.1, Math.max(0, (now - this.lastRowsMs) / 1000));
      this.plots.setTimeRange(t[0], t[t.length - 1] + ahead);
    }
    this.frames++;
  }
}

function mul(x: number | null, f: number): number | null {
  return x === null ? null : x * f;
}

function isEnded(status: string): boolean {
  return status !== "running" && status !== "starting";
}
