# One entry point per chore. `make demo` and `make test` work on a fresh clone: they
# create .venv (or reuse it) and install the package with constraints.txt, which pins
# the CPU build of torch that lies on this machine's disk.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
OUT ?= out/demo

.PHONY: install test demo lint bench clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip 2>/dev/null || true
	$(PY) -m pip install -q -c constraints.txt -e '.[vision,viz,distributed,gym,export,test,dev]'
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist loadgroup

demo: $(STAMP)
	$(VENV)/bin/compliant-hand info
	$(VENV)/bin/compliant-hand demo --out $(OUT)

lint: $(STAMP)
	$(VENV)/bin/ruff check compliant_hand tests benchmarks examples
	$(VENV)/bin/ruff format --check compliant_hand
	$(VENV)/bin/mypy compliant_hand

bench: $(STAMP)
	$(PY) benchmarks/bench_model.py
	$(PY) benchmarks/bench_controller.py
	$(PY) benchmarks/bench_rollout.py

clean:
	rm -rf $(VENV) out .pytest_cache
