# Respira — `make test` and `make demo` set up what they need, then run.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
BLENDER := .venv-blender/.installed

VALIDATOR := tools/gltf-validator/node_modules/.package-lock.json
DECODER   := tools/gltf-decode/node_modules/.package-lock.json
SURVEY    := survey/dist/index.html
NODE_WS   := node_modules/.package-lock.json
JS_DIST   := js/dist/index.js
VIEWER    := viewer/dist/index.html
SCENARIOS := out/differential/scenarios.json
VERSION   := $(shell sed -n 's/^version = "\(.*\)"/\1/p' python/pyproject.toml)

.PHONY: setup test lint format pytest jstest demo avatar stimuli bench vectors dist distcheck clean

setup: $(STAMP) $(VALIDATOR) $(DECODER) $(SURVEY) $(JS_DIST) $(VIEWER) $(BLENDER)

# the npm workspaces (js/: the TypeScript runtime)
$(NODE_WS): package-lock.json package.json js/package.json viewer/package.json
	npm ci --no-audit --no-fund --loglevel=error

$(JS_DIST): $(NODE_WS) $(wildcard js/src/*.ts) js/tsconfig.json js/tsconfig.build.json spec/affects.json spec/study.json
	npm run build -w js

# the live viewer (Vite + three.js), served by `respira view`; its render mode drives the renderer
$(VIEWER): $(NODE_WS) $(JS_DIST) viewer/package.json viewer/index.html viewer/vite.config.ts viewer/tsconfig.json $(wildcard viewer/src/*) spec/faces.json spec/bones.json
	npm run build -w viewer

$(VALIDATOR): tools/gltf-validator/package-lock.json
	npm ci --prefix tools/gltf-validator --no-audit --no-fund --loglevel=error

# meshopt/Draco decoders for compressed avatars (respira avatar add-breathing)
$(DECODER): tools/gltf-decode/package-lock.json
	npm ci --prefix tools/gltf-decode --no-audit --no-fund --loglevel=error

# the survey's front end (jsPsych, bundled by Vite), served by `respira study serve`
$(SURVEY): survey/package-lock.json survey/index.html survey/admin.html survey/vite.config.ts $(wildcard survey/src/*)
	npm --prefix survey ci --no-audit --no-fund --loglevel=error
	npm --prefix survey run build

# bpy (Blender from PyPI) for the Blender test of `respira bake`, in a venv of its own: bpy needs
# numpy < 2 and Python 3.11 exactly (python/requirements-blender.lock says why)
$(BLENDER): python/requirements-blender.lock
	@if $(PYTHON) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then \
	  $(PYTHON) -m venv .venv-blender && .venv-blender/bin/pip install -q -r python/requirements-blender.lock && touch $(BLENDER); \
	else echo "bpy needs Python 3.11 ($(PYTHON) is not): the Blender test of respira bake will not run"; fi

$(STAMP): python/pyproject.toml python/requirements.lock
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -c python/requirements.lock -e 'python[dev]'
	touch $(STAMP)

## test: every test suite of the project (lint; Python unit, property, vector, avatar, study and
## survey tests; TypeScript type check, vectors, properties and the differential test against Python;
## the wheel and the npm tarball installed and used outside the repository)
test: setup lint pytest jstest distcheck

ESLINT_DIRS := js viewer survey/src bench tools

## lint: one style everywhere — ruff (lint + format) for Python, ESLint (typescript-eslint) and
## Prettier for TypeScript and JavaScript; `make format` applies what can be applied
lint: setup
	$(BIN)/ruff check python bench tools
	$(BIN)/ruff format --check python bench tools
	npx eslint $(ESLINT_DIRS)
	npx prettier --check .

## format: apply the project's style (ruff format and import order, Prettier, ESLint's fixes)
format: setup
	$(BIN)/ruff check --select I --fix python bench tools
	$(BIN)/ruff format python bench tools
	npx prettier --write --log-level warn .
	npx eslint --fix $(ESLINT_DIRS)

pytest: setup
	$(BIN)/pytest python/tests -q

jstest: setup
	npm run typecheck -w js
	$(BIN)/python tools/differential/make_scenarios.py $(SCENARIOS)
	npm test -w js
	npm run typecheck -w viewer
	npm test -w viewer

## dist: the wheel, the sdist (the wheel built from it) and the npm tarball, into dist/
dist: setup
	rm -rf dist
	$(BIN)/python -m build --outdir dist python
	npm pack -w js --pack-destination dist --silent

## distcheck: what dist/ holds, installed outside the repository and used as a user would
distcheck: dist
	$(BIN)/python tools/dist/check-wheel.py --wheel dist/respira-$(VERSION)-py3-none-any.whl
	node tools/dist/check-npm.mjs --tarball dist/respira-$(VERSION).tgz

## avatar: build the default virtual human (cached; rebuilt only when stale) and its contact sheet
avatar: setup
	$(BIN)/respira avatar build --contact out/avatar-contact.png

## demo: sets everything up, builds the avatar, writes the plots, then serves the live viewer on
## http://127.0.0.1:8000 (Ctrl-C stops it)
demo: setup avatar
	$(BIN)/respira affects
	$(BIN)/respira plot --all -o out/
	$(BIN)/respira plot --figure1 -o out/figure1.png
	@echo "plots written to out/"
	$(BIN)/respira view

## stimuli: render the study's 28 videos (+ pairs, contact sheet, plots) into out/stimuli and
## verify them from their pixels (about 7 minutes on 2 cores); then `respira study serve`.
## `make stimuli PRESETS=respira2026`: the second preset set, into out/stimuli-respira2026
PRESETS ?= paper2010
STIMULI := out/stimuli$(if $(filter-out paper2010,$(PRESETS)),-$(PRESETS))
stimuli: setup avatar
	$(BIN)/respira study render --presets $(PRESETS) --out $(STIMULI)
	$(BIN)/respira study verify $(STIMULI) --plots $(STIMULI)/verify

## bench: the benchmarks (ratios against a baseline measured in the same run)
bench: setup
	$(BIN)/python bench/bench_engine.py
	node bench/bench_js.mjs
	$(BIN)/python bench/bench_speech.py
	node bench/bench_speech.mjs
	$(BIN)/python bench/bench_serve.py
	$(BIN)/python bench/bench_survey.py
	$(BIN)/python bench/bench_render.py
	$(BIN)/python bench/bench_study.py

## vectors: regenerate spec/vectors/ from their scenarios (then review the diff)
vectors: setup
	$(BIN)/python tools/vectors/generate.py

clean:
	rm -rf $(VENV) .venv-blender out dist node_modules js/dist viewer/dist tools/gltf-validator/node_modules survey/node_modules survey/dist
