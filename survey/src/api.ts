// The survey's JSON API (see docs/survey.md). Every mutating request carries a request id made
// here (a UUID: the id of a creation is as secret as the resume code it makes); a request that
// fails on the network or gets a 5xx is sent again with the same id, so the server applies it
// at most once, and a repeat that arrives after the first was applied gets the first answer.

// The page learns positions, states and play ids, never a video's condition (the server keeps
// the assignment; the video's URL is the SHA-256 of its file).
export interface Trial {
  position: number;
  state: string;
  rated: boolean;
}

export interface Session {
  participant: string;
  trials: Trial[];
  rated: number;
  total: number;
  next_position: number | null;
  completed: boolean;
  completion_code: string | null;
  completion_url?: string;
  /** the session's videos' length in all (28 or 56 videos), for the time the survey takes */
  watch_ms: number;
}

export interface Option {
  value: string;
  label: string;
}

export interface Study {
  states: string[];
  /** a participant's videos: 28 per preset set they rate (56 within subjects with two sets) */
  n_trials: number;
  scale: { min: number; max: number; low: string; high: string };
  demographics: { field: string; question: string; options: Option[] }[];
  platforms: Record<string, [string, string, string]>;
  /** what the consent page calls each platform's participant id, e.g. "Prolific ID" */
  platform_labels: Record<string, string>;
  /** platform ids are erased at the latest this many days after the session began */
  platform_id_days: number;
  consent_html?: string;
}

export interface Play {
  position: number;
  state: string;
  play_id: string;
  video: string;
  min_watch_ms: number;
}

export interface Stored {
  position: number;
  rating: number;
  rated: number;
  total: number;
  next_position: number | null;
}

/** A refusal from the server: HTTP status, machine-readable code, message. */
export class ApiError extends Error {
  constructor(
    readonly status: number,
    readonly code: string,
    message: string,
    readonly body: Record<string, unknown> = {},
  ) {
    super(message);
  }
}

export function newRequestId(): string {
  if (typeof crypto.randomUUID === "function") return crypto.randomUUID();
  const bytes = crypto.getRandomValues(new Uint8Array(16));
  return Array.from(bytes, (b) => b.toString(16).padStart(2, "0")).join("");
}

type Listener = (retrying: boolean) => void;
let onConnection: Listener = () => {};
/** Called with true while requests are being retried after network failures, false once through. */
export function onConnectionChange(listener: Listener): void {
  onConnection = listener;
}

const sleep = (ms: number) => new Promise((resolve) => setTimeout(resolve, ms));

async function call<T>(method: string, path: string, code: string | null, body?: object): Promise<T> {
  const headers: Record<string, string> = { Accept: "application/json" };
  if (code) headers.Authorization = `Bearer ${code}`;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  const payload = body === undefined ? undefined : JSON.stringify(body);
  let delay = 500;
  for (let attempt = 0; ; attempt++) {
    let response: Response | null;
    try {
      response = await fetch(path, { method, headers, body: payload, cache: "no-store" });
    } catch {
      response = null; // network failure: try again with the same request id
    }
    if (response && response.status < 500) {
      if (attempt > 0) onConnection(false);
      const data = await response.json().catch(() => ({}));
      if (!response.ok) {
        throw new ApiError(
          response.status,
          String(data.error ?? "error"),
          String(data.message ?? response.statusText),
          data,
        );
      }
      return data as T;
    }
    onConnection(true);
    await sleep(delay);
    delay = Math.min(delay * 2, 8000);
  }
}

export const api = {
  study: () => call<Study>("GET", "/api/study", null),
  start: (demographics: Record<string, string>, platform: Record<string, string> | null) =>
    call<{ resume_code: string; session: Session }>("POST", "/api/participants", null, {
      request_id: newRequestId(),
      consent: true,
      demographics,
      ...(platform ? { platform } : {}),
    }),
  session: (code: string) => call<Session>("GET", "/api/session", code),
  resume: (code: string) =>
    call<Session>("POST", "/api/session/resume", code, { request_id: newRequestId() }),
  save: (code: string) => call<Session>("POST", "/api/session/save", code, { request_id: newRequestId() }),
  play: (code: string, position: number) =>
    call<Play>("POST", "/api/session/play", code, { request_id: newRequestId(), position }),
  rate: (code: string, body: Record<string, unknown>) =>
    call<Stored>("POST", "/api/session/ratings", code, body),
  complete: (code: string) =>
    call<{ completion_code: string; completion_url?: string }>("POST", "/api/session/complete", code, {
      request_id: newRequestId(),
    }),
};
