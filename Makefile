# Both targets create or reuse .venv and install what they need.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TORCH_CPU := torch==2.13.0

.PHONY: demo test lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# The CPU build of torch goes in first, so the project's torch>=2.2 is already satisfied
# and pip does not pull a CUDA build of several GB.
$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install --quiet $(TORCH_CPU)
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/loopfit learn cartpole-regulator --seed 0 --out runs/demo --force

# Two worker processes: the suite's time on the 2-core CI machine halves (pytest-xdist).
test: $(STAMP)
	$(BIN)/python -m pytest -n 2

lint: $(STAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

bench: $(STAMP)
	$(BIN)/loopfit bench nfq-cartpole-regulator --config bench/configs/nfq-cartpole-regulator.yaml

clean:
	rm -rf $(VENV) runs .pytest_cache
