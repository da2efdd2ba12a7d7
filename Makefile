# defa-yade front door. All Python runs on Debian's interpreter, the one YADE is built for.
PY := /usr/bin/python3
export PYTHONPATH := $(CURDIR)
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: setup test test-fast study study-quick materials calibrate check-law bench bench-law diagnose validate-diagnosis validate-confounded validate-confounded-pooled determine predict ship-determinations ship-runs dashpot-effect energy-balance resolution check-signatures worker scheduler clean

setup:
	@./setup.sh

test: setup
	$(PY) -m pytest -q -p no:cacheprovider tests

test-fast: setup      ## the unit tests that need no YADE
	$(PY) -m pytest -q -p no:cacheprovider -m "not yade" tests

materials: setup
	$(PY) -m postprocess.materials_table

calibrate: setup
	$(PY) -m yade_scripts.model.calibrate

study: setup materials calibrate
	$(PY) -m yade_scripts.study configs/study.json

study-quick: setup materials
	$(PY) -m yade_scripts.study configs/study-quick.json

check-law: setup
	$(PY) -m yade_scripts.model.check_law configs/check-law.json

bench: bench-law

BENCH ?= configs/bench-law.json
bench-law: setup     ## one YADE thread, as each study case runs (yade_threads in law.json); BENCH=configs/bench-mechanisms.json for the mechanisms only
	OMP_NUM_THREADS=$(or $(THREADS),1) $(PY) -m yade_scripts.model.bench_law $(BENCH)

diagnose: setup materials     ## the paper's records against the model and the effect library [RECORDS="name or path/to/own.json ..."]
	$(PY) -m inverse.diagnose paper configs/diagnosis.json $(if $(RECORDS),--records $(RECORDS))

SEED ?= 1
N ?= 12
validate-diagnosis: setup     ## blind: make validate-diagnosis SEED=<int> N=<int> [CONFIG=<diagnosis validation config>]
	$(PY) -m inverse.diagnose validate $(SEED) $(N) $(or $(CONFIG),configs/diagnosis-validation.json)

validate-confounded: setup     ## parameter offsets + hidden effects, determination in the loop: make validate-confounded SEED=<int> N=<int> [CONFIG=...]
	$(PY) -m inverse.diagnose confounded $(SEED) $(N) $(or $(CONFIG),configs/confounded-validation.json)

validate-confounded-pooled:     ## the scores of every finished confounded validation together, each rate with its 95 % interval
	$(PY) -m inverse.diagnose pooled

RECORD ?= paper-wc0.6
determine: setup materials     ## link parameters from a record: make determine RECORD=<name>
	$(PY) -m inverse.determine determine $(RECORD)

FROM ?= paper-wc0.6
TO ?= paper-wc0.9
predict: setup     ## blind prediction of a record from another's determination: make predict FROM=<name> TO=<name>
	$(PY) -m inverse.determine predict $(FROM) $(TO)

ship-determinations:     ## copy the current determinations of the paper's records and their predictions into materials/determined/
	$(PY) -m inverse.determine ship $(or $(RECORDS),paper-wc0.6 paper-wc0.9)

ship-runs: setup     ## build and ship the runs every confounded-validation record starts from (library, parameter steps, base-set tests) into materials/shipped-runs/ [CONFIG=...]
	$(PY) -m inverse.ship_runs $(or $(CONFIG),configs/confounded-validation.json)

dashpot-effect: setup     ## the links' dashpots against global damping alone: every regime over 8 seeds at 1, 2 and 4 x the plate speed
	$(PY) -m yade_scripts.material_effect $(or $(CONFIG),configs/dashpot-effect.json)

energy-balance: setup     ## where the work on a full-size case goes: work in against held and lost (damping, dashpots, friction, cracks, bars) [CONFIG=...]
	$(PY) -m yade_scripts.energy_balance $(or $(CONFIG),configs/energy-balance.json)

resolution: setup materials     ## which disk radius has the full-size regimes (seeds per radius) [CONFIG=configs/resolution-sn2.json: the lateral-stress specimen; configs/resolution-tension.json: the direct tension test]
	$(PY) -m yade_scripts.resolution $(or $(CONFIG),configs/resolution.json)

check-signatures: setup materials     ## whether the effects' changes on the diagnosis' reduced specimens are the full-size ones
	$(PY) -m inverse.runs.signature_check configs/signature-check.json

ADDR ?=
worker: setup     ## a Dask worker for a study on a cluster: make worker ADDR=tcp://scheduler:8786
	@test -n "$(ADDR)" || { echo "make worker: give the scheduler's address, e.g. make worker ADDR=tcp://host:8786" >&2; exit 2; }
	$(PY) -m distributed.cli.dask_worker $(ADDR) --nthreads 1

scheduler: setup  ## the Dask scheduler of a cluster (prints its address)
	$(PY) -m distributed.cli.dask_scheduler

clean:
	rm -rf results/check-law results/bench
