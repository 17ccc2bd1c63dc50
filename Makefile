# Set-up and the two main jobs. Every install step uses constraints.txt (torch==2.13.0, CPU).
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip install -q -c constraints.txt
OUT ?= out

.PHONY: venv venv-ompl17 demo test test-all bench clean

venv: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml constraints.txt
	python3 -m venv $(VENV)
	$(PIP) torch==2.13.0
	$(PIP) -e '.[test,ompl,onnx,cpp,serve,serve-test,ros2,ray]'
	touch $@

# ompl==1.7.0 binds ABIT*/AIT*/EIT* but aborts at interpreter exit: it lives in its own venv,
# used only by ppnet's isolated planner workers (see docs/referee.md).
venv-ompl17: .venv-ompl17/.installed

# ppnet itself is installed there (its dependencies from pyproject.toml, pinned by constraints.txt):
# the worker imports ppnet, so that venv gets what ppnet needs from the one list, not a copy of it.
.venv-ompl17/.installed: pyproject.toml constraints.txt
	python3 -m venv .venv-ompl17
	.venv-ompl17/bin/python -m pip install -q -c constraints.txt ompl==1.7.0 -e .
	touch $@

demo: venv
	$(VENV)/bin/ppnet demo --out $(OUT)/demo

# pytest exits 5 when it collects no tests; that is not a failure here.
# the ompl 1.7 venv too, so that the ABIT* / AIT* / EIT* tests run here and in CI
test: venv venv-ompl17
	$(PY) -m pytest -q; rc=$$?; if [ $$rc -eq 5 ]; then exit 0; else exit $$rc; fi

test-all: venv
	$(PY) -m pytest -q -m ''

bench: venv venv-ompl17
	$(PY) benchmarks/bench_generate.py --count 10000
	$(PY) benchmarks/bench_label_quality.py
	$(PY) benchmarks/bench_planners.py --out $(OUT)/bench_planners

clean:
	rm -rf $(VENV) .venv-ompl17 $(OUT) .pytest_cache
