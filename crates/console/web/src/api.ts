// The console's JSON API: every call carries the token (when one is set) and every error answer
// becomes an ApiError with the server's message, so the page can show it.

const TOKEN_KEY = "absbench.token";

/** Takes `?token=` from the page's own URL into sessionStorage, then drops it from the address bar. */
export function initToken(): void {
  const url = new URL(window.location.href);
  const t = url.searchParams.get("token");
  if (t !== null) {
    sessionStorage.setItem(TOKEN_KEY, t);
    url.searchParams.delete("token");
    history.replaceState(null, "", url.pathname + url.search + url.hash);
  }
}

export function token(): string | null {
  return sessionStorage.getItem(TOKEN_KEY);
}

export class ApiError extends Error {
  status: number;
  body: any;
  constructor(status: number, message: string, body: any) {
    super(message);
    this.status = status;
    this.body = body;
  }
}

export interface CallOptions {
  method?: string;
  body?: unknown;
  headers?: Record<string, string>;
  signal?: AbortSignal;
}

export async function api<T = any>(path: string, opts: CallOptions = {}): Promise<T> {
  const headers: Record<string, string> = { Accept: "application/json", ...(opts.headers ?? {}) };
  const t = token();
  if (t) headers["Authorization"] = `Bearer ${t}`;
  let body: string | undefined;
  if (opts.body !== undefined) {
    headers["Content-Type"] = "application/json";
    body = JSON.stringify(opts.body);
  }
  let resp: Response;
  try {
    resp = await fetch(path, { method: opts.method ?? "GET", headers, body, signal: opts.signal });
  } catch (e) {
    if ((e as Error).name === "AbortError") throw e;
    throw new ApiError(0, `cannot reach the console server (${(e as Error).message})`, null);
  }
  const text = await resp.text();
  let data: any = null;
  if (text.length > 0) {
    try {
      data = JSON.parse(text);
    } catch {
      data = text;
    }
  }
  if (!resp.ok) {
    const msg =
      data && typeof data === "object" && typeof data.error === "string"
        ? data.error
        : `${resp.status} ${resp.statusText}${typeof data === "string" && data ? ": " + data.slice(0, 200) : ""}`;
    throw new ApiError(resp.status, msg, data);
  }
  return data as T;
}

/** A URL for a plain link (downloads): the token goes in the query. */
export function withToken(path: string): string {
  const t = token();
  if (!t) return path;
  return path + (path.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(t);
}

export function wsUrl(path: string): string {
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  return withToken(`${proto}//${location.host}${path}`);
}

// ---- Types of the API's answers (the parts the page uses) ----

export interface Info {
  version: string;
  bench: string;
  token_required: boolean;
  data_dir: string;
  limits: Record<string, unknown>;
  controller_kinds: string[];
  live: { run_id: string } | null;
  control: { held: boolean; since_s?: number | null };
}

export interface Example {
  name: string;
  title?: string;
  description?: string;
}

export interface Problem {
  line: number;
  col: number;
  message: string;
  severity: "error" | "warning";
}

export interface Validation {
  ok: boolean;
  problems: Problem[];
  plan: { name: string; controller: string; duration_s: number; control_period_s: number } | null;
}

export interface RunInfo {
  id: string;
  name: string;
  mode: string;
  status: string;
  t_end_s: number;
  channels: string[];
}

export interface RunListItem {
  id: string;
  name: string;
  status: string;
  controller?: string;
  started?: string;
  stopping_distance_m?: number | null;
  [k: string]: unknown;
}

export interface Trace {
  channels: string[];
  columns: number[][];
  rows_total: number;
  stride: number;
}
