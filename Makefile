# The two commands: `make demo` (the main job on the embedded default) and `make test`.
# Both create .venv and install ictus into it when it is missing or pyproject.toml changed.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.ictus-installed

.PHONY: demo test lint bench clean venv chromium

venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

demo: $(STAMP)
	$(BIN)/ictus demo --out out/demo

test: $(STAMP) chromium
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks
	$(BIN)/python -m pytest

# Headless Chromium for the web player's browser tests: installed with apt when run as root (as .ci/run does);
# otherwise pytest ends with a notice naming the skipped browser tests.
chromium:
	@if [ ! -x /usr/bin/chromium ] && [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing chromium for the browser tests (apt-get)"; \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1 || \
	  { apt-get update -qq >/dev/null 2>&1 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1; } || \
	  echo "could not install chromium; the browser tests will be skipped"; \
	fi

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

# speed and quality benchmarks (minutes; results in benchmarks/results/)
bench: $(STAMP)
	for b in bench_learn bench_baselines bench_beats bench_conduct bench_video bench_batch bench_robot bench_model_order bench_live bench_live_10min; do \
	  $(BIN)/python -m benchmarks.$$b || exit 1; done
	$(BIN)/ictus benchmark --models 1,2,3,4,5,6,7 --subjects 1 --seeds 3 --json benchmarks/results/benchmark_simulated.json
	$(BIN)/ictus benchmark --real --json benchmarks/results/benchmark_lasa.json

clean:
	rm -rf out .pytest_cache
