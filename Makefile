# passgraph: two commands do all the set-up.
#   make demo   the main job on the built-in example and scene
#   make test   the test suite (starts its own Xvfb for the editor tests)
#   make fuzz   the fuzz tests at length (100 000 files each, some 100 000 edit steps; not part of make test)
# The venv is made with Debian's own python3 where it has venv support (python3-venv, installed
# below): built with profile-guided and link-time optimisation, it compiles graphs about 1.4x
# faster than a Python built from source with default options, such as pyenv's (README.md).
# `make PY=python3 ...` makes it with the python3 on PATH instead.
SYSTEM_PY := /usr/bin/python3
PY ?= $(shell $(SYSTEM_PY) -c 'import sys, ensurepip; sys.exit(sys.version_info < (3, 11))' 2>/dev/null \
        && echo $(SYSTEM_PY) || echo python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
APT_PACKAGES := python3-venv libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 glslang-tools spirv-tools xvfb xdotool x11-utils
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: demo test fuzz bench gallery system venv clean

demo: $(STAMP)
	$(BIN)/passgraph demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

# tests/fuzz with the long Hypothesis profile (tests/fuzz/conftest.py); FUZZ_EXAMPLES=N files per file
# test and FUZZ_EDIT_CASES=N runs of edits for a shorter run; PASSGRAPH_FUZZ_PROGRESS=FILE to follow a long one
FUZZ_EXAMPLES ?= 100000
FUZZ_EDIT_CASES ?= 3000
fuzz: $(STAMP)
	PASSGRAPH_FUZZ=long PASSGRAPH_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) PASSGRAPH_FUZZ_EDIT_CASES=$(FUZZ_EDIT_CASES) \
	  $(BIN)/python -m pytest -q tests/fuzz --hypothesis-show-statistics

bench: $(STAMP)
	$(BIN)/python -m benchmarks

# every example rendered small into docs/gallery/, and the README's table of them
gallery: $(STAMP)
	$(BIN)/python -m nodegraph.gallery

# Debian packages: venv support for Debian's python3, Mesa's EGL (headless OpenGL, no GPU
# needed), the Khronos GLSL reference compiler, Xvfb and xdotool for the editor tests.
system:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -q && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q $$missing; \
	fi

$(STAMP): pyproject.toml | system
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

clean:
	rm -rf $(VENV) out
