# tangle — thin wrappers around cargo. Every target installs what a fresh machine lacks.
CARGO ?= cargo
TANGLE := target/release/tangle

.PHONY: all build test bench sweep lammps-golden fmt clean

all: build

build:
	$(CARGO) build --release

## make test: every unit, integration and doc test, optimised (the README's test command).
test:
	$(CARGO) test --release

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

## make sweep: the default job. The checkpointed pipeline (issue 4) is not built yet.
sweep: build
	@echo "make sweep: the pipeline (pluviate -> vibrate -> pull over a parameter grid) is not implemented yet;"
	@echo "            see README.md 'Status'. The engine is usable through 'make test' and 'make bench'."
	@exit 2

## make lammps-golden: regenerate tests/golden/ from LAMMPS (installs mpich and a venv).
lammps-golden:
	bash reference/lammps/setup.sh
	reference/lammps/run_golden.sh

fmt:
	$(CARGO) fmt --all

clean:
	$(CARGO) clean
