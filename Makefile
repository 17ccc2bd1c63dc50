# Set-up and the two main jobs. Every install step uses constraints.txt (torch==2.13.0, CPU).
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip install -q -c constraints.txt
OUT ?= out

.PHONY: venv demo test test-all bench clean

venv: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml constraints.txt
	python3 -m venv $(VENV)
	$(PIP) torch==2.13.0
	$(PIP) -e '.[test,ompl,onnx]'
	touch $@

demo: venv
	$(VENV)/bin/ppnet demo --out $(OUT)/demo

# pytest exits 5 when it collects no tests; that is not a failure here.
test: venv
	$(PY) -m pytest -q; rc=$$?; if [ $$rc -eq 5 ]; then exit 0; else exit $$rc; fi

test-all: venv
	$(PY) -m pytest -q -m ''

bench: venv
	$(PY) benchmarks/bench_generate.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
