/**
 * Models from the user's files: dropped on the page (the overlay shows while something is
 * dragged over it) or chosen with the file chooser ("open a model…"). A .gltf comes with its .bin
 * and textures, all dropped or chosen together; what to do with them is the caller's (`open`).
 */

import type { Messages } from "./messages.js";

/** What the file chooser offers. */
export const ACCEPT = ".glb,.gltf,.vrm,.bin,.png,.jpg,.jpeg,.webp,.ktx2";

export class ModelDrop {
  private readonly overlay: HTMLElement;
  private readonly input: HTMLInputElement;
  private depth = 0;

  /** `open` gets the files dropped or chosen; a drop with no file is said in `messages`. */
  constructor(
    parent: HTMLElement,
    private readonly open: (files: File[]) => void,
    private readonly messages: Messages,
  ) {
    this.overlay = document.createElement("div");
    this.overlay.id = "drop";
    this.overlay.innerHTML = "<div>Drop a <b>.glb</b>, <b>.gltf</b> or <b>.vrm</b> model to load it</div>";
    parent.appendChild(this.overlay);
    this.input = document.createElement("input");
    this.input.type = "file";
    this.input.accept = ACCEPT;
    this.input.multiple = true;
    this.input.hidden = true;
    this.input.id = "model-file";
    parent.appendChild(this.input);

    window.addEventListener("dragenter", (e) => {
      e.preventDefault();
      this.depth++;
      this.overlay.classList.add("on");
    });
    window.addEventListener("dragover", (e) => {
      e.preventDefault();
      if (e.dataTransfer) e.dataTransfer.dropEffect = "copy";
    });
    window.addEventListener("dragleave", () => {
      if (--this.depth <= 0) {
        this.depth = 0;
        this.overlay.classList.remove("on");
      }
    });
    window.addEventListener("drop", (e) => {
      e.preventDefault();
      this.depth = 0;
      this.overlay.classList.remove("on");
      const files = [...(e.dataTransfer?.files ?? [])];
      if (files.length) this.open(files);
      else
        this.messages.show("error", "nothing to load was dropped (drop a .glb, .gltf or .vrm file)", {
          key: "model",
          seconds: 10,
        });
    });
    this.input.addEventListener("change", () => {
      const files = [...(this.input.files ?? [])];
      this.input.value = "";
      if (files.length) this.open(files);
    });
  }

  /** Open the file chooser. */
  choose(): void {
    this.input.click();
  }
}
