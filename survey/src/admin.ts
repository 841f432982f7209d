// The researcher's view: progress of the study, and the data in long format (CSV, JSON).
// The admin token is asked once and kept in sessionStorage (gone when the tab is closed).

import "./style.css";

const TOKEN = "respira-admin-token";
const root = document.getElementById("admin") as HTMLElement;

interface Cell {
  n: number;
  mean: number | null;
}

interface SetProgress {
  presets: string;
  /** whether this server serves the set's videos now */
  served: boolean;
  /** the sessions that rate this set (a within-subjects session rates both) */
  sessions: { started: number; completed: number };
  ratings: number;
  states: ({ state: string } & Record<"control" | "expressive", Cell>)[];
}

interface Progress {
  participants: {
    started: number;
    completed: number;
    in_progress: number;
    saved: number;
    resumed: number;
    repeated_platform_ids: number;
  };
  ratings: { total: number; expected_per_participant: number; last_rated_at: string | null };
  median_duration_s: number | null;
  platform_id_days: number;
  /** how this server runs the sets: single (one set), within or between */
  design: string;
  designs: { design: string; presets: string | null; started: number; completed: number }[];
  sets: SetProgress[];
}

const DESIGNS: Record<string, string> = {
  single: "one preset set",
  within: "within subjects (every participant rates both sets)",
  between: "between subjects (each participant is assigned one set)",
};

function esc(text: string): string {
  return text.replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}

async function get(path: string, token: string): Promise<Response> {
  return fetch(path, { headers: { Authorization: `Bearer ${token}` }, cache: "no-store" });
}

function login(message = ""): void {
  root.innerHTML = `<div class="card form-card">
      <h2>Admin view</h2>
      <label class="field-label" for="token">Admin token</label>
      <input id="token" class="code-input" type="password" autocomplete="off" />
      ${message ? `<p class="error" role="alert">${esc(message.charAt(0).toUpperCase() + message.slice(1))}</p>` : ""}
      <button class="jspsych-btn btn-primary" id="enter" type="button">Show progress</button>
    </div>`;
  const input = document.getElementById("token") as HTMLInputElement;
  const enter = () => {
    sessionStorage.setItem(TOKEN, input.value.trim());
    void show();
  };
  document.getElementById("enter")?.addEventListener("click", enter);
  input.addEventListener("keydown", (e) => {
    if (e.key === "Enter") enter();
  });
  input.focus();
}

function duration(seconds: number | null): string {
  if (seconds === null) return "–";
  if (seconds < 120) return `${Math.round(seconds)} s`;
  if (seconds < 7200) return `${(seconds / 60).toFixed(1)} min`;
  return `${(seconds / 3600).toFixed(1)} h`;
}

function cell(c: Cell): string {
  return `<td>${c.n}</td><td>${c.mean === null ? "–" : c.mean.toFixed(2)}</td>`;
}

async function show(): Promise<void> {
  const token = sessionStorage.getItem(TOKEN) ?? "";
  if (!token) return login();
  const response = await get("/api/admin/progress", token);
  if (!response.ok) {
    const body = await response.json().catch(() => ({}));
    sessionStorage.removeItem(TOKEN);
    return login(body.message ?? `the server answered ${response.status}`);
  }
  const p = (await response.json()) as Progress;
  const tables = p.sets
    .map((set) => {
      const rows = set.states
        .map((s) => `<tr><td>${esc(s.state)}</td>${cell(s.control)}${cell(s.expressive)}</tr>`)
        .join("");
      const note = set.served ? "" : " (not served now)";
      return `<h3 data-testid="set-${esc(set.presets)}">${esc(set.presets)}${note}: ${set.ratings} ratings,
          ${set.sessions.started} sessions started, ${set.sessions.completed} completed</h3>
        <table class="progress">
          <thead><tr><th>state</th><th>control n</th><th>mean</th><th>expressive n</th><th>mean</th></tr></thead>
          <tbody>${rows}</tbody>
        </table>`;
    })
    .join("");
  const designs = p.designs
    .map(
      (d) =>
        `<tr><td>${esc(d.design)}</td><td>${esc(d.presets ?? "both")}</td><td>${d.started}</td><td>${d.completed}</td></tr>`,
    )
    .join("");
  root.innerHTML = `
    <div class="stats">
      <div class="stat"><b>${p.participants.started}</b><span>started</span></div>
      <div class="stat"><b>${p.participants.completed}</b><span>completed</span></div>
      <div class="stat"><b>${p.participants.in_progress}</b><span>in progress</span></div>
      <div class="stat"><b>${p.participants.saved}</b><span>saved a session</span></div>
      <div class="stat"><b>${p.participants.resumed}</b><span>came back</span></div>
      <div class="stat"><b>${p.ratings.total}</b><span>ratings</span></div>
      <div class="stat"><b>${duration(p.median_duration_s)}</b><span>median time to complete</span></div>
      <div class="stat" data-testid="repeated"><b>${p.participants.repeated_platform_ids}</b>
        <span>platform ids with more than one session</span></div>
    </div>
    <div class="card">
      <h2>Sessions per design and set</h2>
      <p data-testid="design">This server runs ${esc(DESIGNS[p.design] ?? p.design)}: ${p.ratings.expected_per_participant} videos
      per participant.</p>
      <table class="progress" data-testid="designs">
        <thead><tr><th>design</th><th>set</th><th>started</th><th>completed</th></tr></thead>
        <tbody>${designs}</tbody>
      </table>
    </div>
    <div class="card">
      <h2>Ratings per state</h2>
      ${tables}
      <p class="hint">Last rating: ${esc(p.ratings.last_rated_at ?? "none yet")}</p>
    </div>
    <div class="card">
      <h2>Data</h2>
      <p>Ratings in long format (<code>participant, state, condition, position, rating, response_time_ms,
      rated_at, play_to_rating_ms, presets</code>), and one row per participant (demographics, timing,
      platform ids, design and assigned set).</p>
      <div class="downloads">
        <button class="jspsych-btn btn-primary" data-export="ratings.csv">ratings.csv</button>
        <button class="jspsych-btn" data-export="ratings.json">ratings.json</button>
        <button class="jspsych-btn" data-export="participants.csv">participants.csv</button>
        <button class="jspsych-btn" data-export="participants.json">participants.json</button>
        <button class="jspsych-btn" id="refresh">Refresh</button>
        <button class="jspsych-btn" id="logout">Sign out</button>
      </div>
    </div>
    <div class="card">
      <h2>Platform ids</h2>
      <p>Prolific and MTurk ids are kept only to pay the participants, and erased at the latest
      ${p.platform_id_days} days after a session began. Once you have paid the completed sessions, erase
      their ids now (the sessions in progress keep theirs). The participants export keeps the
      platform's name and <code>platform_sessions</code>.</p>
      <div class="downloads">
        <button class="jspsych-btn" id="forget">Erase the platform ids of completed sessions</button>
        <span id="forgotten" role="status"></span>
      </div>
    </div>`;
  root
    .querySelectorAll<HTMLButtonElement>("[data-export]")
    .forEach((b) => b.addEventListener("click", () => void download(b.dataset.export ?? "", token)));
  document.getElementById("refresh")?.addEventListener("click", () => void show());
  document.getElementById("forget")?.addEventListener("click", () => void forget(token));
  document.getElementById("logout")?.addEventListener("click", () => {
    sessionStorage.removeItem(TOKEN);
    login();
  });
}

async function forget(token: string): Promise<void> {
  if (!window.confirm("Erase the platform ids of every completed session? This cannot be undone.")) return;
  const response = await fetch("/api/admin/forget-platform-ids", {
    method: "POST",
    headers: { Authorization: `Bearer ${token}`, "Content-Type": "application/json" },
    body: "{}",
    cache: "no-store",
  });
  const body = await response.json().catch(() => ({}));
  const status = document.getElementById("forgotten");
  if (status) {
    status.textContent = response.ok
      ? `Erased the platform ids of ${body.erased} completed session(s).`
      : `Not erased: ${body.message ?? response.status}`;
  }
}

async function download(name: string, token: string): Promise<void> {
  const response = await get(`/api/admin/${name}`, token);
  if (!response.ok) return login(`download failed: ${response.status}`);
  const url = URL.createObjectURL(await response.blob());
  const a = document.createElement("a");
  a.href = url;
  a.download = `respira-${name}`;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

void show();
