// The bench console page: test editor, run panel, live plots, results and controller surfaces.
import "./style.css";
import { api, ApiError, initToken, type Info } from "./api";
import { $, errMsg, toast } from "./ui";
import { Editor } from "./editor";
import { RunPanel } from "./run";
import { Results } from "./results";
import { Controllers } from "./controllers";

initToken();

const tabs = Array.from(document.querySelectorAll<HTMLButtonElement>(".tabs [role=tab]"));
const listeners: ((tab: string) => void)[] = [];

export function showTab(name: string): void {
  for (const t of tabs) t.setAttribute("aria-selected", String(t.dataset.tab === name));
  for (const p of Array.from(document.querySelectorAll<HTMLElement>(".tab-panel"))) p.hidden = p.id !== `tab-${name}`;
  sessionStorage.setItem("absbench.tab", name);
  for (const l of listeners) l(name);
}
for (const t of tabs) t.addEventListener("click", () => showTab(t.dataset.tab!));

async function boot(): Promise<void> {
  let info: Info | null = null;
  try {
    info = await api<Info>("/api/info");
    $("#bench-label").textContent = `bench ${info.bench} · v${info.version}`;
  } catch (e) {
    $("#bench-label").textContent = "server not reachable";
    if (e instanceof ApiError && e.status === 401)
      toast("The console needs a token: open the page as …/?token=YOUR_TOKEN (" + e.message + ")");
    else toast("Cannot read the bench's description: " + errMsg(e));
  }
  const editor = new Editor(info);
  const results = new Results();
  const run = new RunPanel(editor, () => showTab("live"), () => results.refresh());
  const controllers = new Controllers(info);
  listeners.push((tab) => {
    run.onTab(tab);
    results.onTab(tab);
    controllers.onTab(tab);
  });
  (window as any).__absbench = { editor, run, results, controllers };
  const saved = sessionStorage.getItem("absbench.tab");
  showTab(saved && document.getElementById(`tab-${saved}`) ? saved : "editor");
  await Promise.allSettled([editor.load(), results.refresh(), controllers.load(), run.start()]);
  document.body.dataset.ready = "1";
}

boot().catch((e) => toast("The page failed to start: " + errMsg(e)));
