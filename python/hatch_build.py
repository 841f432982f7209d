"""Build hook: the wheel carries the contract and the built front ends.

A wheel gets ``respira/_spec`` (``spec/``: the presets, schemas and vectors), ``respira/_viewer``
(the built viewer, ``viewer/dist``) and ``respira/_survey`` (the survey's front end,
``survey/dist``), so that ``respira view``, ``respira render``, ``respira avatar build`` and
``respira study serve`` work from an installed package with no repository. An sdist carries the
same folders under ``_assets/``, and a wheel built from the sdist takes them from there. An
editable install carries nothing: it finds them in the repository.
"""

from __future__ import annotations

from pathlib import Path

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

#: name → (the folder in the repository, a file it must hold)
ASSETS = {
    "spec": ("spec", "affects.json"),
    "viewer": ("viewer/dist", "index.html"),
    "survey": ("survey/dist", "index.html"),
}


class AssetsHook(BuildHookInterface):
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        if self.target_name == "wheel" and version == "editable":
            return
        root = Path(self.root)
        for name, (folder, marker) in ASSETS.items():
            source = root.parent / folder
            if not (source / marker).is_file():
                source = root / "_assets" / name  # building a wheel from the sdist
            if not (source / marker).is_file():
                raise RuntimeError(
                    f"respira: cannot build the {self.target_name}: {root.parent / folder / marker} is "
                    "missing (run `make setup`, which builds the viewer and the survey, or `make dist`)"
                )
            target = f"respira/_{name}" if self.target_name == "wheel" else f"_assets/{name}"
            build_data["force_include"][str(source)] = target
