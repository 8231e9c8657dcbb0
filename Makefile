# semgrasp — two commands on a fresh machine: `make demo` and `make test`.
# Each runs `setup` first when it has not run yet (or when pyproject.toml changed).

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
SETUP_STAMP := $(VENV)/.semgrasp-setup

# torch and torchvision must come as a matching pair. These pairs are the ones this project is
# tested with; override TORCH_SPEC for another build (a CUDA version of your choice, say).
ifeq ($(shell uname -m),aarch64)
TORCH_SPEC ?= torch==2.9.1 torchvision==0.24.1
else
TORCH_SPEC ?= torch==2.14.1 torchvision==0.29.1
endif
# sapien is installed without its declared dependencies: it names opencv-python, which would
# clash with opencv-python-headless (both own `cv2`). Its other needs are the `sim` extra.
SAPIEN_SPEC ?= sapien==3.0.3
# VULKAN=0 skips the software Vulkan driver (for a machine whose GPU driver SAPIEN can use).
VULKAN ?= 1
VULKAN_DIR ?= .vendor/vulkan

.PHONY: setup demo test lint format clean

setup: $(SETUP_STAMP)

$(SETUP_STAMP): pyproject.toml Makefile scripts/install-vulkan.sh scripts/one-opencv.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q "setuptools>=68" wheel
	$(PY) -m pip install -q $(TORCH_SPEC)
	$(PY) -m pip install -q --no-deps $(SAPIEN_SPEC)
	$(PY) -m pip install -q -e '.[dev,sim,export,tensorboard,cluster]'
	bash scripts/one-opencv.sh $(PY)
ifeq ($(VULKAN),1)
	bash scripts/install-vulkan.sh $(VULKAN_DIR)
	mkdir -p $(VENV)/share/semgrasp
	cp $(VULKAN_DIR)/icd.json $(VENV)/share/semgrasp/vulkan-icd.json
endif
	touch $(SETUP_STAMP)

demo: setup
	$(VENV)/bin/semgrasp demo --out runs/demo --overwrite

test: setup
	$(VENV)/bin/pytest
	$(VENV)/bin/semgrasp score --suite sample --junit runs/score/sample.xml --out runs/score/sample.json

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(PY) scripts/check_layers.py

format: setup
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

clean:
	rm -rf $(VENV) .vendor build *.egg-info .pytest_cache .ruff_cache
