/**
 * Visible messages: bad input (a model that fails to load, a URL that points nowhere, a value out
 * of range) is said on the page, in a box the user can close, and the page keeps working.
 */

export type Kind = "error" | "warning" | "info";

export class Messages {
  private readonly box: HTMLElement;

  constructor(parent: HTMLElement) {
    // parent: the left column under the information box
    this.box = document.createElement("div");
    this.box.id = "messages";
    this.box.setAttribute("role", "status");
    this.box.setAttribute("aria-live", "polite");
    parent.appendChild(this.box);
  }

  /**
   * Show `text`. A message with a `key` replaces the previous one with that key (e.g. the model's
   * "no breathing targets"); `seconds` > 0 closes it by itself.
   */
  show(
    kind: Kind,
    text: string,
    options: { key?: string; seconds?: number; title?: string; details?: string } = {},
  ): HTMLElement {
    if (options.key) this.clear(options.key);
    const el = document.createElement("div");
    el.className = `message ${kind}`;
    if (options.key) el.dataset.key = options.key;
    const body = document.createElement("div");
    body.className = "text";
    if (options.title) {
      const t = document.createElement("strong");
      t.textContent = options.title;
      body.appendChild(t);
      body.appendChild(document.createElement("br"));
    }
    // `commands` in backticks are shown as code
    for (const [i, part] of text.split("`").entries()) {
      if (i % 2) {
        const code = document.createElement("code");
        code.textContent = part;
        body.appendChild(code);
      } else {
        body.appendChild(document.createTextNode(part));
      }
    }
    if (options.details) {
      const d = document.createElement("details");
      const summary = document.createElement("summary");
      summary.textContent = "details";
      d.append(summary, document.createTextNode(options.details));
      body.appendChild(d);
    }
    const close = document.createElement("button");
    close.className = "close";
    close.type = "button";
    close.title = "close";
    close.setAttribute("aria-label", "close this message");
    close.textContent = "×";
    close.addEventListener("click", () => el.remove());
    el.append(body, close);
    this.box.appendChild(el);
    while (this.box.children.length > 6) this.box.firstElementChild?.remove();
    if (options.seconds && options.seconds > 0) setTimeout(() => el.remove(), options.seconds * 1000);
    return el;
  }

  /** Close the messages with `key`. */
  clear(key: string): void {
    for (const el of [...this.box.querySelectorAll<HTMLElement>(".message")])
      if (el.dataset.key === key) el.remove();
  }

  /** The texts shown now (for tests). */
  texts(): string[] {
    return [...this.box.querySelectorAll<HTMLElement>(".message .text")].map((e) => e.textContent ?? "");
  }
}
