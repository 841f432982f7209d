// The participant's path: welcome → consent → demographics → resume code → instructions →
// the session's videos (28; 56 when the survey runs two preset sets within subjects), each rated
// 1–10 once it has played → completion code. Each step is a jsPsych
// timeline; the server holds the truth (trial order, what is rated), this page only follows it.
// The resume code is kept in localStorage, so a reload continues where the participant was.

import { initJsPsych, type JsPsych } from "jspsych";
import CallFunction from "@jspsych/plugin-call-function";
import HtmlButtonResponse from "@jspsych/plugin-html-button-response";
import Instructions from "@jspsych/plugin-instructions";
import SurveyHtmlForm from "@jspsych/plugin-survey-html-form";
import SurveyMultiChoice from "@jspsych/plugin-survey-multi-choice";
import VideoButtonResponse from "@jspsych/plugin-video-button-response";
// jsPsych's own stylesheet is not imported: it embeds the Open Sans font files (470 kB);
// style.css gives the few layout rules its plugins rely on.
import "./style.css";

import {
  api,
  ApiError,
  newRequestId,
  onConnectionChange,
  type Play,
  type Session,
  type Study,
  type Trial,
} from "./api";

const STORE = "respira-survey-code";
const PLATFORM_STORE = "respira-survey-platform";
// as the server: a letter or digit first (a spreadsheet takes "-…", "=…" for a formula)
const ID = /^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$/;

const target = document.getElementById("survey") as HTMLElement;
const progress = document.getElementById("progress") as HTMLElement;
const progressText = document.getElementById("progress-text") as HTMLElement;
const progressFill = document.getElementById("progress-fill") as HTMLElement;
const saveButton = document.getElementById("save") as HTMLButtonElement;
const noticeBox = document.getElementById("notice") as HTMLElement;
const footer = document.getElementById("foot") as HTMLElement;

let study: Study;

// ----- small helpers ----------------------------------------------------------------------
const sleep = (ms: number) => new Promise((resolve) => setTimeout(resolve, ms));

function esc(text: string): string {
  return text.replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}

function cap(text: string): string {
  return text.charAt(0).toUpperCase() + text.slice(1);
}

function notice(text: string | null): void {
  noticeBox.hidden = text === null;
  noticeBox.textContent = text ?? "";
}

function showProgress(session: Session | null, position?: number): void {
  progress.hidden = session === null;
  saveButton.hidden = session === null;
  if (!session) return;
  const shown = position ?? Math.min(session.rated + 1, session.total);
  progressText.textContent = `Video ${shown} of ${session.total}`;
  progressFill.style.width = `${(100 * session.rated) / session.total}%`;
}

/** A fresh jsPsych instance on the page's area (each instance adds its own content wrapper). */
function newJsPsych(): JsPsych {
  target.replaceChildren();
  return initJsPsych({ display_element: target });
}

async function run(timeline: object[]): Promise<JsPsych> {
  const jsPsych = newJsPsych();
  await jsPsych.run(timeline as never);
  window.scrollTo(0, 0);
  return jsPsych;
}

function button(label: string, index: number, primary = 0): string {
  return `<button class="jspsych-btn ${index === primary ? "btn-primary" : "btn-secondary"}">${label}</button>`;
}

/** One page of text with buttons; the index of the button chosen. */
async function page(html: string, choices: string[], primary = 0): Promise<number> {
  let choice = -1;
  await run([
    {
      type: HtmlButtonResponse,
      stimulus: `<div class="card">${html}</div>`,
      choices,
      button_layout: "flex",
      button_html: (label: string, index: number) => button(label, index, primary),
      on_finish: (data: { response: number }) => {
        choice = data.response;
      },
    },
  ]);
  return choice;
}

function codeBox(code: string): string {
  return `<div class="code" data-testid="resume-code">${esc(code)}</div>`;
}

/** "two for each of": how many videos of each state a session of `n` has (2, or 4 with two sets). */
function perState(n: number): string {
  const each = Math.round(n / study.states.length);
  const word = ["none", "one", "two", "three", "four", "five", "six"][each] ?? String(each);
  return `${word} for each of`;
}

function minutes(session: Session): number {
  const watching = session.watch_ms + session.total * 250;
  return Math.max(5, Math.round((watching + session.total * 12000) / 60000 / 5) * 5);
}

function platformFromUrl(): Record<string, string> | null {
  const query = new URLSearchParams(window.location.search);
  for (const [platform, [pid, studyId, sessionId]] of Object.entries(study.platforms)) {
    const id = query.get(pid);
    if (!id || !ID.test(id)) continue;
    const found: Record<string, string> = { platform, pid: id };
    const s = query.get(studyId);
    const e = query.get(sessionId);
    if (s && ID.test(s)) found.study = s;
    if (e && ID.test(e)) found.session = e;
    sessionStorage.setItem(PLATFORM_STORE, JSON.stringify(found));
    // keep the identifiers out of the address bar (and of anything copied from it)
    window.history.replaceState(null, "", window.location.pathname);
    return found;
  }
  const kept = sessionStorage.getItem(PLATFORM_STORE);
  return kept ? (JSON.parse(kept) as Record<string, string>) : null;
}

/** What is said about privacy: "anonymous" without a platform id; with one (Prolific, MTurk)
 * "pseudonymous", naming the id and how long it is kept (the server erases it after that). */
interface Privacy {
  fact: string;
  consent: string;
  codeHint: string;
  footer: string;
}

function privacy(platform: Record<string, string> | null): Privacy {
  const nothingElse = "no name, e-mail, IP address or browser details";
  if (!platform) {
    return {
      fact: `<b>Anonymous</b>: ${nothingElse}`,
      consent: `<p><b>Taking part is voluntary and anonymous.</b> You will answer four questions about
        yourself (age band, gender, education, region) and rate ${study.n_trials} videos. Nothing else is
        stored: no name, no e-mail, no IP address, no details of your browser or device.</p>
        <p>Your ratings are stored as you give them. You can stop at any time; if you stop, the ratings
        you gave so far stay in the study's data, without anything that identifies you.</p>`,
      codeHint: "it is not linked to you in any way",
      footer: `Anonymous study: ${nothingElse} are stored.`,
    };
  }
  const label = study.platform_labels[platform.platform] ?? "platform ID";
  const days = study.platform_id_days;
  return {
    fact: `<b>Pseudonymous</b>: your ${esc(label)} is stored with your answers, only to pay you, and is
      deleted after payment — at the latest ${days} days after you start; ${nothingElse}`,
    consent: `<p><b>Taking part is voluntary. Your answers are pseudonymous:</b> they are stored with your
      ${esc(label)}, which the researchers need to pay you and to see that each person takes part once.
      Your ${esc(label)} is deleted once you have been paid, at the latest ${days} days after you start;
      from then on nothing links your answers to you.</p>
      <p>You will answer four questions about yourself (age band, gender, education, region) and rate
      ${study.n_trials} videos. Nothing else is stored: no name, no e-mail, no IP address, no details of
      your browser or device.</p>
      <p>Your ratings are stored as you give them. You can stop at any time; if you stop, the ratings you
      gave so far stay in the study's data.</p>`,
    codeHint: "keep it to yourself",
    footer: `Pseudonymous study: your ${label} is kept at most ${days} days; ${nothingElse} are stored.`,
  };
}

// ----- the pages --------------------------------------------------------------------------
async function welcome(platform: Record<string, string> | null): Promise<void> {
  showProgress(null);
  footer.textContent = privacy(platform).footer;
  const choice = await page(
    `<h1>How do virtual humans breathe when they feel?</h1>
     <p class="lead">In this study you watch short videos of a virtual human and say how well it seems
     to experience an emotion or another affective state, such as excitement, relief or fear.</p>
     <ul class="facts">
       <li><b>${study.n_trials} short videos</b>, ${perState(study.n_trials)} ${study.states.length} states</li>
       <li>${privacy(platform).fact}</li>
       <li><b>Take a break any time</b>: your answers are saved as you go</li>
     </ul>`,
    ["Start", "I have a resume code"],
  );
  if (choice === 1) return enterCode(platform, "");
  return consent(platform);
}

async function enterCode(
  platform: Record<string, string> | null,
  error: string,
  previous = "",
): Promise<void> {
  let typed = "";
  let back = false;
  let jsPsych: JsPsych | null = null;
  const runner = run([
    {
      type: SurveyHtmlForm,
      preamble: `<div class="card"><h2>Continue with your resume code</h2>
        <p>Type the code you were given when you started, e.g. <span class="mono">7KQ2M-X9DRA-3VWPT-H8C4E</span>.
        Upper or lower case, with or without dashes.</p></div>`,
      html: `<div class="card form-card">
        <label class="field-label" for="code">Resume code</label>
        <input id="code" name="code" class="code-input" autocomplete="off" autocapitalize="characters"
               spellcheck="false" required maxlength="40" value="${esc(previous)}" />
        ${error ? `<p class="error" role="alert">${esc(cap(error))}</p>` : ""}</div>
        <button type="button" class="jspsych-btn btn-secondary" id="back">Back</button>`,
      button_label: "Continue",
      autofocus: "code",
      on_load: () => {
        // the Back button beside the form's own Continue button
        const submit = document.getElementById("jspsych-survey-html-form-next");
        const backButton = document.getElementById("back");
        if (submit && backButton) {
          const actions = document.createElement("div");
          actions.className = "form-actions";
          submit.replaceWith(actions);
          actions.append(submit, backButton);
        }
        backButton?.addEventListener("click", () => {
          back = true;
          jsPsych?.finishTrial({ response: { code: "" } });
        });
      },
      on_finish: (data: { response: { code: string } }) => {
        typed = data.response.code ?? "";
      },
    },
  ]);
  jsPsych = await runner;
  if (back) return welcome(platform);
  const code = typed.trim().toUpperCase();
  try {
    const session = await api.resume(code);
    localStorage.setItem(STORE, code);
    return continueSession(code, session);
  } catch (e) {
    if (e instanceof ApiError && e.status < 500) return enterCode(platform, e.message, typed.trim());
    throw e;
  }
}

async function consent(platform: Record<string, string> | null): Promise<void> {
  const text =
    study.consent_html ??
    `<h2>Before you start</h2>
     <p>This study is part of research on how the breathing of a virtual human changes how people
     perceive its emotions. It takes about 20 minutes.</p>
     ${privacy(platform).consent}
     <p>Do you agree to take part?</p>`;
  const choice = await page(text, ["I agree — continue", "I do not agree"]);
  if (choice !== 0) {
    await page(
      `<h2>Thank you</h2><p>You chose not to take part. Nothing has been stored.
      You can close this window.</p>`,
      [],
    );
    return;
  }
  return demographics(platform);
}

async function demographics(platform: Record<string, string> | null): Promise<void> {
  let answers: Record<string, string> = {};
  await run([
    {
      type: SurveyMultiChoice,
      preamble: `<div class="card"><h2>About you</h2><p>Four questions, for the description of the
        participants as a group.</p></div>`,
      questions: study.demographics.map((q) => ({
        prompt: q.question,
        name: q.field,
        options: q.options.map((o) => o.label),
        required: true,
      })),
      button_label: "Continue",
      on_finish: (data: { response: Record<string, string> }) => {
        answers = data.response;
      },
    },
  ]);
  const values: Record<string, string> = {};
  for (const q of study.demographics) {
    values[q.field] = q.options.find((o) => o.label === answers[q.field])?.value ?? "";
  }
  const started = await api.start(values, platform);
  localStorage.setItem(STORE, started.resume_code);
  sessionStorage.removeItem(PLATFORM_STORE);
  await page(
    `<h2>Your resume code</h2>
     <p>Your answers are saved as you go. If you need to stop, you can continue later — on this device
     or any other — with this code:</p>
     ${codeBox(started.resume_code)}
     <p class="hint">Write it down or copy it now. It is the only way back to your session from another
     device; ${privacy(platform).codeHint}.</p>`,
    ["Continue"],
  );
  await instructions(started.session);
  return trials(started.resume_code, started.session);
}

/** How a state's videos follow each other: as one pair, or (two preset sets) as two pairs. */
function pairs(session: Session): string {
  if (session.total <= 2 * study.states.length) {
    return `<p>The two videos of a state follow each other. They may differ only a little: watch the whole
      body, not just the face.</p>`;
  }
  return `<p>The videos come in pairs: the two videos of a pair show the same state and follow each other.
    Each state comes in two pairs, at different times. The videos may differ only a little: watch the
    whole body, not just the face, and rate each video on its own.</p>`;
}

async function instructions(session: Session): Promise<void> {
  const { low, high, min, max } = study.scale;
  const states = study.states.map((s) => `<span class="chip">${s}</span>`).join(" ");
  await run([
    {
      type: Instructions,
      pages: [
        `<div class="card"><h2>What you will see</h2>
          <p>${session.total} short videos of a virtual human, ${perState(session.total)} these
          ${study.states.length} affective states:</p><p class="chips">${states}</p>
          ${pairs(session)}</div>`,
        `<div class="card"><h2>How to rate</h2>
          <p>After each video, rate how well the virtual human appears to be experiencing the state
          named above the video:</p>
          <div class="scale-demo"><span><b>${min}</b> — ${esc(low)}</span><span><b>${max}</b> — ${esc(high)}</span></div>
          <p>The rating buttons become active once the video has finished. You can watch it again
          before you rate. There are no right or wrong answers.</p></div>`,
        `<div class="card"><h2>Breaks</h2>
          <p>Every rating is saved the moment you give it. Need a break? Press <b>Save and continue
          later</b> at the top: you can come back with your resume code, here or on another device.</p>
          <p>The videos take about ${minutes(session)} minutes in all.</p></div>`,
      ],
      show_clickable_nav: true,
      allow_keys: false,
      button_label_previous: "Back",
      button_label_next: "Next",
    },
  ]);
}

async function welcomeBack(code: string, session: Session): Promise<void> {
  if (session.completed) return finished(code, session.completion_code ?? "", session.completion_url);
  showProgress(null);
  const choice = await page(
    `<h2>Welcome back</h2>
     <p>You have rated <b>${session.rated} of ${session.total}</b> videos. Your ratings so far are saved.</p>`,
    ["Continue", "Read the instructions again", "I am someone else — start a new survey"],
  );
  if (choice === 2) {
    localStorage.removeItem(STORE);
    return welcome(null);
  }
  const resumed = await api.resume(code);
  if (choice === 1) await instructions(resumed);
  return trials(code, resumed);
}

async function continueSession(code: string, session: Session): Promise<void> {
  if (session.completed) return finished(code, session.completion_code ?? "", session.completion_url);
  await page(
    `<h2>Welcome back</h2><p>You have rated <b>${session.rated} of ${session.total}</b> videos.</p>`,
    ["Continue", "Read the instructions again"],
  ).then(async (choice) => {
    if (choice === 1) await instructions(session);
  });
  return trials(code, session);
}

// ----- the videos -------------------------------------------------------------------------
async function trials(code: string, start: Session): Promise<void> {
  let session = start;
  let play: Play | null = null;
  let trial: Trial | null = null;
  let rating: number | null = null;
  let endedAt: number | null = null;
  let clickedAt: number | null = null;
  let inVideo = false;
  let saveRequested = false;
  const jsPsych = newJsPsych();

  const resync = async () => {
    session = await api.session(code);
    showProgress(session);
  };

  saveButton.disabled = false;
  saveButton.onclick = () => {
    saveRequested = true;
    saveButton.disabled = true;
    if (inVideo) jsPsych.abortExperiment();
  };

  const grant = {
    type: CallFunction,
    async: true,
    func: (done: () => void) => {
      play = null;
      trial = session.trials.find((t) => t.position === session.next_position) ?? null;
      if (!trial || saveRequested) return done();
      showProgress(session, trial.position);
      api
        .play(code, trial.position)
        .then((granted) => {
          play = granted;
        })
        .catch(async (e) => {
          if (!(e instanceof ApiError)) throw e;
          await resync(); // the server's state decides what comes next
        })
        .finally(done);
    },
  };

  const scale = Array.from({ length: study.scale.max - study.scale.min + 1 }, (_, i) =>
    String(study.scale.min + i),
  );

  const video = {
    type: VideoButtonResponse,
    stimulus: () => [play!.video],
    choices: scale,
    button_layout: "flex",
    button_html: (label: string) =>
      `<button class="jspsych-btn rating" aria-label="rating ${label}">${label}</button>`,
    response_allowed_while_playing: false,
    autoplay: true,
    controls: false,
    prompt: () =>
      `<div class="anchors"><span>${study.scale.min} — ${esc(study.scale.low)}</span>
       <span>${study.scale.max} — ${esc(study.scale.high)}</span></div>`,
    on_load: () => {
      inVideo = true;
      endedAt = null;
      clickedAt = null;
      decorateVideo(trial!, session, {
        ended: () => {
          if (endedAt === null) endedAt = performance.now();
        },
        clicked: () => {
          clickedAt = performance.now();
        },
      });
    },
    on_finish: (data: { response: number | null }) => {
      inVideo = false;
      rating = typeof data.response === "number" ? study.scale.min + data.response : null;
    },
  };

  const submit = {
    type: CallFunction,
    async: true,
    func: (done: () => void) => {
      submitRating().finally(done);
    },
  };

  const submitRating = async () => {
    if (!trial || !play || rating === null) return;
    const body = {
      request_id: newRequestId(),
      position: trial.position,
      state: trial.state,
      play_id: play.play_id,
      rating,
      response_time_ms: Math.max(
        0,
        Math.round((clickedAt ?? performance.now()) - (endedAt ?? performance.now())),
      ),
    };
    for (let tries = 0; tries < 20; tries++) {
      try {
        const stored = await api.rate(code, body);
        const t = session.trials.find((x) => x.position === stored.position);
        if (t) t.rated = true;
        session.rated = stored.rated;
        session.next_position = stored.next_position;
        showProgress(session);
        return;
      } catch (e) {
        if (!(e instanceof ApiError)) throw e;
        if (e.code === "too_early") {
          await sleep(250); // the server's clock is a little behind; same request id, so at most once
          continue;
        }
        break; // replay (already stored), stale play, …: the server's state decides
      }
    }
    await resync();
  };

  const loop = {
    timeline: [grant, { timeline: [video, submit], conditional_function: () => play !== null }],
    loop_function: () => session.next_position !== null && !saveRequested,
  };

  await jsPsych.run([loop]);
  saveButton.onclick = null;
  if (saveRequested) return saved(code);
  if (session.next_position === null) return finish(code);
  return trials(code, session);
}

function decorateVideo(trial: Trial, session: Session, on: { ended: () => void; clicked: () => void }): void {
  const v = document.getElementById("jspsych-video-button-response-stimulus") as HTMLVideoElement;
  const wrapper = v.parentElement as HTMLElement;
  const buttons = document.getElementById("jspsych-video-button-response-btngroup") as HTMLElement;
  v.muted = true;
  v.playsInline = true;
  v.setAttribute("playsinline", "");
  v.disablePictureInPicture = true;
  v.classList.add("stimulus");
  wrapper.classList.add("stage");

  const pair = session.trials.filter((t) => t.state === trial.state);
  const which = pair.findIndex((t) => t.position === trial.position) + 1;
  const head = document.createElement("div");
  head.className = "trial-head";
  head.innerHTML = `<div class="trial-kicker">${esc(cap(trial.state))} · video ${which} of ${pair.length}</div>
    <div class="trial-question">How well does the virtual human appear to be experiencing
    <b>${esc(trial.state)}</b>?</div>`;
  wrapper.before(head);

  const row = document.createElement("div");
  row.className = "trial-row";
  const status = document.createElement("span");
  status.className = "trial-status";
  status.textContent = "Watch the video — the rating buttons become active when it ends.";
  row.append(status);
  wrapper.after(row);

  const overlay = document.createElement("button");
  overlay.type = "button";
  overlay.className = "play-overlay";
  overlay.textContent = "▶ Play the video";
  overlay.hidden = true;
  overlay.addEventListener("click", () => {
    overlay.hidden = true;
    void v.play().catch(() => (overlay.hidden = false));
  });
  wrapper.append(overlay);

  const replay = document.createElement("button");
  replay.type = "button";
  replay.className = "replay";
  replay.textContent = "↻ Watch again";
  replay.hidden = true;
  replay.addEventListener("click", () => {
    v.currentTime = 0;
    void v.play();
  });
  row.append(replay);

  v.addEventListener("ended", () => {
    on.ended();
    status.textContent = "Choose your rating:";
    status.classList.add("ready");
    replay.hidden = false;
  });
  v.addEventListener("playing", () => (overlay.hidden = true));
  // play() is refused when the browser blocks autoplay: offer a button instead
  v.addEventListener("loadeddata", () => {
    if (v.paused && !v.ended) void v.play().catch(() => (overlay.hidden = false));
  });
  const source = v.querySelector("source");
  source?.addEventListener("error", () => {
    status.textContent = "The video could not be loaded.";
    overlay.textContent = "Try again";
    overlay.hidden = false;
    overlay.onclick = () => {
      status.textContent = "Watch the video — the rating buttons become active when it ends.";
      v.load();
    };
  });
  buttons.addEventListener(
    "click",
    (event) => {
      const b = (event.target as HTMLElement).closest("button");
      if (b && !b.disabled) on.clicked();
    },
    { capture: true },
  );
}

// ----- saving and the end -----------------------------------------------------------------
async function saved(code: string): Promise<void> {
  const session = await api.save(code);
  showProgress(null);
  const choice = await page(
    `<h2>Your progress is saved</h2>
     <p>You have rated <b>${session.rated} of ${session.total}</b> videos. To continue later, open this
     page again — this browser remembers you — or enter your resume code on any device:</p>
     ${codeBox(code)}
     <p class="hint">You can close this window now.</p>`,
    ["Continue now", "Forget me on this browser"],
  );
  if (choice === 1) {
    localStorage.removeItem(STORE);
    await page(
      `<h2>Done</h2><p>This browser no longer holds your code. To continue, open the survey
      and choose <i>I have a resume code</i>:</p>${codeBox(code)}`,
      [],
    );
    return;
  }
  return trials(code, await api.resume(code));
}

async function finish(code: string): Promise<void> {
  const done = await api.complete(code);
  return finished(code, done.completion_code, done.completion_url);
}

async function finished(_code: string, completionCode: string, url?: string): Promise<void> {
  showProgress(null);
  const link = url
    ? `<p><a class="jspsych-btn btn-primary link-btn" href="${esc(url)}" rel="noreferrer">Return to the
       recruitment site</a></p>`
    : "";
  await page(
    `<h2>Thank you!</h2>
     <p>You have rated all the videos. Your completion code is:</p>
     <div class="code" data-testid="completion-code">${esc(completionCode)}</div>
     <p class="hint">If you were recruited on a platform such as Prolific or MTurk, enter this code there.
     You can close this window.</p>${link}`,
    [],
  );
}

// ----- start ------------------------------------------------------------------------------
async function main(): Promise<void> {
  onConnectionChange((retrying) =>
    notice(retrying ? "The connection to the server was lost — trying again…" : null),
  );
  study = await api.study();
  const platform = platformFromUrl();
  const code = localStorage.getItem(STORE);
  if (code) {
    try {
      return await welcomeBack(code, await api.session(code));
    } catch (e) {
      if (!(e instanceof ApiError) || e.status >= 500) throw e;
      localStorage.removeItem(STORE); // a code this survey does not know (e.g. a reset study)
    }
  }
  return welcome(platform);
}

main().catch((error: unknown) => {
  console.error(error);
  showProgress(null);
  target.innerHTML = `<div class="card"><h2>Something went wrong</h2>
    <p>${esc(error instanceof Error ? error.message : String(error))}</p>
    <p>Your ratings so far are saved. Please reload the page to continue.</p></div>`;
});
