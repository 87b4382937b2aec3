# tangle — thin wrappers around cargo. Every target installs what a fresh machine lacks.
CARGO ?= cargo
TANGLE := target/release/tangle

.PHONY: all build test bench sweep paper deps pyenv lammps-golden fmt clean

all: build

## deps: the system libraries a fresh machine lacks (HDF5 through apt when root).
deps:
	@if ! pkg-config --exists hdf5 2>/dev/null; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing libhdf5-dev and pkg-config (apt)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends libhdf5-dev pkg-config >/dev/null; \
	  else \
	    echo "HDF5 is missing. Run: sudo apt-get install libhdf5-dev pkg-config"; exit 1; \
	  fi; \
	fi

## pyenv: the Python venv (h5py, numpy) the schema and example tests use.
pyenv: .venv/.stamp
.venv/.stamp:
	python3 -m venv .venv
	.venv/bin/pip install -q h5py numpy
	touch $@

build: deps
	$(CARGO) build --release

## make test: every unit, integration and doc test, optimised (the README's test command).
test: deps pyenv
	TANGLE_PYTHON=$(CURDIR)/.venv/bin/python $(CARGO) test --release

## make bench: step-loop speed on settling and vibrating beds of 100 and 1000 staples.
bench: build
	@echo "== tangle step-loop benchmark (sphere-steps per second; 2 threads unless TANGLE_THREADS) =="
	@for scene in pluviation vibration; do \
	  for n in 100 1000; do \
	    steps=$$( [ $$n -le 100 ] && echo 3000 || echo 500 ); \
	    printf '%-11s %5s staples: ' $$scene $$n; \
	    $(TANGLE) bench speed --scene $$scene --staples $$n --steps $$steps $${TANGLE_THREADS:+--threads $$TANGLE_THREADS} | tail -1; \
	  done; \
	done
	@printf 'entanglement count: '; $(TANGLE) bench entanglement --staples 1000

## make sweep: the default job, pipelines/quick.toml, into runs/quick/ (resumes if interrupted).
sweep: build
	$(TANGLE) run pipelines/quick.toml

## make paper: the paper's grid (months with the flexible model; resumable).
paper: build
	$(TANGLE) run pipelines/paper.toml

## make lammps-golden: regenerate tests/golden/ from LAMMPS (installs mpich and a venv).
lammps-golden:
	bash reference/lammps/setup.sh
	reference/lammps/run_golden.sh

fmt:
	$(CARGO) fmt --all

clean:
	$(CARGO) clean
