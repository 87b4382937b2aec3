# tangle — thin wrappers around cargo. Every target installs what a fresh machine lacks.
CARGO ?= cargo
TANGLE := target/release/tangle

.PHONY: all build test bench bench-rigid bench-pull stability sweep paper reproduce reproduce-report deps pyenv lammps-golden fmt clean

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

## pyenv: the Python venv (h5py, numpy, vtk) for the schema and viewer tests and the snapshots,
## and Mesa's EGL + software GL that vtk renders offscreen with (apt, when root).
pyenv: .venv/.stamp-vtk
.venv/.stamp-vtk:
	@if ! ldconfig -p | grep -q libEGL_mesa.so.0 || [ ! -e /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing Mesa EGL and software GL (apt) for offscreen rendering"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends libegl1 libegl-mesa0 libgl1-mesa-dri >/dev/null; \
	  else \
	    echo "Mesa EGL is missing. Run: sudo apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"; exit 1; \
	  fi; \
	fi
	python3 -m venv .venv
	.venv/bin/pip install -q h5py numpy 'vtk>=9.3,<10'
	touch $@

build: deps
	$(CARGO) build --release

## make test: every unit, integration and doc test, optimised (the README's test command).
## It starts a one-node SLURM (installing it through apt when root) for the SLURM integration
## test and stops it afterwards, whatever the outcome.
SLURM_TEST_DIR ?= /tmp/tangle-slurm-test
test: deps pyenv
	bash tests/slurm/cluster.sh start $(SLURM_TEST_DIR)
	SLURM_CONF=$(SLURM_TEST_DIR)/slurm.conf TANGLE_REQUIRE_SLURM=1 \
	  TANGLE_PYTHON=$(CURDIR)/.venv/bin/python $(CARGO) test --release; \
	  rc=$$?; bash tests/slurm/cluster.sh stop $(SLURM_TEST_DIR); exit $$rc

## make bench: tangle against LAMMPS (pip lammps, 2 MPI ranks; installed by
## reference/lammps/setup.sh) on the same scenes — 100, 300 and 1000 staples settling in the
## paper's box and the same boxes vibrating: same spheres, bonds, laws, time step and steps.
## Prints sphere-steps per second for both and their ratio (measured in the same run).
BENCH_DIR := target/bench-lammps
bench: build
	@bash reference/lammps/setup.sh >/dev/null
	@echo "== sphere-steps per second: tangle ($${TANGLE_THREADS:-all} threads) vs LAMMPS ($${TANGLE_LAMMPS_RANKS:-2} MPI ranks) =="
	@printf '%-11s %7s %7s %12s %12s %7s\n' scene staples steps tangle LAMMPS ratio
	@for scene in pluviation vibration; do \
	  for n in 100 300 1000; do \
	    steps=$$( [ $$n -le 100 ] && echo 3000 || { [ $$n -le 300 ] && echo 1500 || echo 500; } ); \
	    t=$$($(TANGLE) bench speed --scene $$scene --staples $$n --steps $$steps $${TANGLE_THREADS:+--threads $$TANGLE_THREADS} | grep '^sphere-steps/s' | awk '{print $$2}'); \
	    $(TANGLE) bench lammps-scene --scene $$scene --staples $$n --out $(BENCH_DIR)/$$scene-$$n >/dev/null; \
	    l=$$(reference/lammps/run_bench.sh $(BENCH_DIR)/$$scene-$$n --steps $$steps --warmup 200 | tail -1 | awk '{print $$2}'); \
	    printf '%-11s %7s %7s %12.4e %12.4e %7.2f\n' $$scene $$n $$steps $$t $$l $$(awk "BEGIN { print $$t / $$l }"); \
	  done; \
	done
	@echo "== wall seconds per simulated second, 1000 staples vibrating: flexible vs rigid staples =="
	@f=$$($(TANGLE) bench speed --scene vibration --staples 1000 --steps 300 | grep 'per simulated second' | awk '{print $$6}'); \
	  r=$$($(TANGLE) bench speed --scene vibration --staples 1000 --steps 300 --model rigid | grep 'per simulated second' | awk '{print $$6}'); \
	  printf 'flexible %12.4e  rigid %12.4e  flexible/rigid %7.2f\n' $$f $$r $$(awk "BEGIN { print $$f / $$r }")
	@printf 'entanglement count: '; $(TANGLE) bench entanglement --staples 1000
	@echo "== roofline of the flexible step: 1000 staples vibrating (bytes, flops, triad bandwidth) =="
	@$(TANGLE) bench speed --scene vibration --staples 1000 --steps 500 --roofline $${TANGLE_THREADS:+--threads $$TANGLE_THREADS} | sed -n '/^roofline/,/^measured/p'
	@$(MAKE) --no-print-directory bench-rigid
	@$(MAKE) --no-print-directory bench-pull

## make bench-rigid: one vibration cycle of the settled 1,000-staple θ = 20° bed (rigid, the
## shipped step of 0.5 of critical), by the segment path and by the sphere path it replaced,
## timed in the same run. The bed is pluviated once into $(BENCH_BED_DIR) (about a minute).
BENCH_BED_DIR := target/bench-bed
BENCH_BED := $(BENCH_BED_DIR)/theta020.0_seed1/pluviation.h5
$(BENCH_BED):
	$(TANGLE) run pipelines/rigid1000_theta20.toml --out $(BENCH_BED_DIR) --only theta020.0_seed1/pluviation >/dev/null
bench-rigid: build $(BENCH_BED)
	@echo "== one vibration cycle of the settled 1000-staple theta = 20 bed, rigid staples: segment path vs sphere path =="
	@s=$$($(TANGLE) bench speed --state $(BENCH_BED) --model rigid --scene vibration --steps 7796 --warmup 0 --rigid-path segments $${TANGLE_THREADS:+--threads $$TANGLE_THREADS} | tail -1 | awk '{print $$5}'); \
	  p=$$($(TANGLE) bench speed --state $(BENCH_BED) --model rigid --scene vibration --steps 7796 --warmup 0 --rigid-path spheres $${TANGLE_THREADS:+--threads $$TANGLE_THREADS} | tail -1 | awk '{print $$5}'); \
	  printf 'segments %8.3f s per cycle  spheres %8.3f s per cycle  spheres/segments %6.2f\n' $$s $$p $$(awk "BEGIN { print $$p / $$s }"); \
	  echo "wall s per cycle: $$s"

## make bench-pull: the cost of a unit of u/L pulling that bed: flexible staples (the paper's
## model) single-rate, with four bond sub-steps per contact step (src/multi_rate.rs), and
## adaptive staples (src/adaptive/: rigid bodies that turn flexible under load, five
## sub-steps), timed in the same run over u/L = 0.0005 each; prints the ratios to single-rate.
## The adaptive figure is the start of a pull, while few staples carry load: its mean flexible
## staples is printed beside it (the 100-staple pulls to u/L = 0.25 of docs/accuracy.md hold
## 4-37 of 100 flexible on average). Long: each run first relaxes the bed and grows the rods in
## (0.02 s, ~29,000 single-rate steps of 54,000 spheres, untimed): several minutes per run.
bench-pull: build $(BENCH_BED)
	@echo "== pulling the settled 1000-staple theta = 20 bed: flexible single-rate, 4 bond sub-steps, adaptive =="
	@T="$${TANGLE_THREADS:+--threads $$TANGLE_THREADS}"; \
	  s=$$($(TANGLE) bench pull --state $(BENCH_BED) --until 0.0005 $$T | grep '^wall s per unit' | awk '{print $$NF}'); \
	  m=$$($(TANGLE) bench pull --state $(BENCH_BED) --until 0.0005 --bond-substeps 4 $$T | grep '^wall s per unit' | awk '{print $$NF}'); \
	  a=$$($(TANGLE) bench pull --state $(BENCH_BED) --until 0.0005 --model adaptive --mean-contacts $$T | grep -E '^(wall s per unit|mean flexible)' | awk '{print $$NF}' | tr '\n' ' '); \
	  set -- $$a; \
	  printf 'single-rate %10.4e  4 sub-steps %10.4e  adaptive %10.4e wall s per unit u/L (adaptive: %s of 1000 staples flexible on average)\n' $$s $$m $$1 $$2; \
	  printf 'single/multi-rate %6.2f  adaptive/flexible %6.3f (flexible/adaptive %5.2f)\n' $$(awk "BEGIN { print $$s / $$m, $$1 / $$s, $$s / $$1 }")

## make stability: the time step from 0.1x to 2x the critical step, 1e6 steps of a 5-staple bed
## settling and vibrating each, with the engine's watch on, flexible and rigid staples (about
## 15 minutes).
stability: build
	$(TANGLE) bench stability --scene pluviation
	$(TANGLE) bench stability --scene vibration
	$(TANGLE) bench stability --scene pluviation --model rigid
	$(TANGLE) bench stability --scene vibration --model rigid

## make sweep: the default job, pipelines/quick.toml, into runs/quick/ (resumes if interrupted).
sweep: build pyenv
	TANGLE_PYTHON=$(CURDIR)/.venv/bin/python $(TANGLE) run pipelines/quick.toml

## make paper: the paper's grid (flexible pluviation and vibration, adaptive pulls: cluster-scale; resumable).
paper: build pyenv
	TANGLE_PYTHON=$(CURDIR)/.venv/bin/python $(TANGLE) run pipelines/paper.toml

## make reproduce: the reproduction of the paper (issue 23, docs/reproduction.md). Runs or resumes
## pipelines/reproduce.toml into $(REPRODUCE_RUNS)/reproduce (100-staple bundles: about a day
## of this 2-core machine, see the file), then the checks of the protocol (the same beds,
## linked in, pulled at half and double speed and with adaptive staples, or vibrated with
## flexible staples) and the finite-size check
## (50, 300 and 1,000 staples), then regenerates the report. Each run resumes where it stopped; Ctrl-C is safe.
## Jobs whose measurement the committed digests hold (docs/reproduction/digests, written by
## the report) are left out, so the grid goes on from a fresh machine without the states:
## run `make reproduce-report` and commit the report before a machine goes away.
REPRODUCE_RUNS ?= ../runs
REPRODUCE_DIGESTS := --digests docs/reproduction/digests
REPRODUCE_SIZES := 50 300 1000
reproduce: build pyenv
	TANGLE_PYTHON=$(CURDIR)/.venv/bin/python $(TANGLE) run pipelines/reproduce.toml --out $(REPRODUCE_RUNS)/reproduce $(REPRODUCE_DIGESTS)
	@for s in speed_half speed_double adaptive flexible_vibration; do \
	  case $$s in speed_*) l="theta090.0_* 0 100";; adaptive) l="theta* 0 100";; *) l="theta*";; esac; \
	  bash tools/link_beds.sh $(REPRODUCE_RUNS)/reproduce $(REPRODUCE_RUNS)/reproduce_$$s $$l && \
	  TANGLE_PYTHON=$(CURDIR)/.venv/bin/python $(TANGLE) run pipelines/reproduce_$$s.toml --out $(REPRODUCE_RUNS)/reproduce_$$s $(REPRODUCE_DIGESTS) || exit $$?; \
	done
	@for n in $(REPRODUCE_SIZES); do \
	  TANGLE_PYTHON=$(CURDIR)/.venv/bin/python $(TANGLE) run pipelines/reproduce_size$$n.toml --out $(REPRODUCE_RUNS)/reproduce_size$$n $(REPRODUCE_DIGESTS) || exit $$?; \
	done
	@$(MAKE) --no-print-directory reproduce-report

## make reproduce-report: docs/reproduction.md, its figures and tables from the stored runs
## and, for jobs whose states this machine no longer has, the committed digests
## (docs/reproduction/digests/); minutes; what is not run yet is reported as pending.
reproduce-report: build
	$(TANGLE) reproduce pipelines/reproduce.toml --runs $(REPRODUCE_RUNS) \
	  $(foreach s,speed_half speed_double adaptive flexible_vibration,--check pipelines/reproduce_$(s).toml) \
	  $(foreach n,$(REPRODUCE_SIZES),--size pipelines/reproduce_size$(n).toml) \
	  --out docs/reproduction.md

## make lammps-golden: regenerate tests/golden/ from LAMMPS (installs mpich and a venv).
lammps-golden:
	bash reference/lammps/setup.sh
	reference/lammps/run_golden.sh

fmt:
	$(CARGO) fmt --all

clean:
	$(CARGO) clean
