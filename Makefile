# The front door. Every target first bootstraps the Debian packages it needs (quick when present).
# CMake presets do the real work: host (optimised + tests), host-asan, cortex-m7 (QEMU).
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
JOBS  ?= $(shell nproc)
OUT   ?= out
TRACK ?= host_sim/tracks/test/test-01-oval.json
# The paper's system by default: the CFN flying on the perception network's waypoints, with
# the two PID pilots on the same waypoints beside it. WAYPOINTS=ground-truth flies on the
# simulator's waypoints instead.
PILOT ?= cfn,pid1,pid2
WAYPOINTS ?= perception
# The bus of `make race`. Nothing outside its private network namespace can listen to it, so it
# sends several frames per datagram (cannelloni's format, docs/protocol.md): faster in lockstep
# than python-can's one frame per datagram (CAN=udp), which python-can programs can read.
CAN ?= udp://239.74.163.2:43113?format=cannelloni
WAYPOINT_FLAG = $(if $(filter perception,$(WAYPOINTS)),--perception,$(if $(filter ground-truth,$(WAYPOINTS)),,$(error WAYPOINTS must be perception or ground-truth)))

CONFIGURE = @mkdir -p build && cmake --preset $(1) -Wno-dev > build/$(1).configure.log 2>&1 \
              || { cat build/$(1).configure.log; exit 1; }
# Ninja's per-file progress lines are dropped; warnings and errors stay visible.
BUILD     = @cmake --build --preset $(1) -j $(JOBS) $(if $(2),--target $(2)) 2>&1 | { grep -vE '^\[[0-9]+/[0-9]+\] ' || true; }

.PHONY: help bootstrap build race race-in-process train train-end2end eval test test-host test-asan test-arm test-slurm firmware-arm bench bench-detail clean

help:
	@echo "make race          fly the paper's system: perception + CFN in fc_sil over the udp CAN bus, PID1 and PID2 beside"
	@echo "                   (TRACK=..., PILOT=cfn,pid1,pid2, WAYPOINTS=perception|ground-truth, CAN=udp for python-can's format)"
	@echo "make race-in-process  the same races with the firmware core linked into the simulator"
	@echo "make test          every test: host, host under ASan+UBSan, Cortex-M7 under QEMU"
	@echo "make test-host     host tests only (fast)"
	@echo "make test-asan     host tests under AddressSanitizer + UBSan"
	@echo "make test-arm      firmware core tests on an emulated Cortex-M7, and the link check"
	@echo "make test-slurm    a one-node Slurm cluster runs the eval and learn-sweep job arrays (docs/cluster.md)"
	@echo "make firmware-arm  cross-build the firmware core for Cortex-M7"
	@echo "make bench         the speed table: every figure against its goal (docs/performance.md)"
	@echo "make bench-detail  each benchmark's own output (firmware step, physics, camera, int8 vs float, SIL)"
	@echo "make train         record datasets, train the CFN and perception nets, export int8 C arrays"
	@echo "make train-end2end record and train the End2End baseline (data/end2end.cfnm)"
	@echo "make eval          the results table (docs/results.md): every test track x policy, plots in out/eval"

bootstrap:
	@bash tools/bootstrap.sh

build: bootstrap
	$(call CONFIGURE,host)
	$(call BUILD,host)

# The race flies over the udp CAN bus with fc_sil as its own process. The bus stays on this
# machine: the race runs in a private network namespace with only a multicast-enabled loopback.
race: build
	@tests/transport/netns_run.sh build/host/tools/cfn race --sil --can '$(CAN)' $(WAYPOINT_FLAG) --track $(TRACK) --pilot $(PILOT) --out $(OUT)

race-in-process: build
	@build/host/tools/cfn race $(WAYPOINT_FLAG) --track $(TRACK) --pilot $(PILOT) --out $(OUT)

test: test-host test-asan test-arm test-slurm

test-host: build
	@ctest --preset host

# The sanitizer build compiles at -O1 with line tables only (-g1; CMakePresets.json): enough for
# symbolised ASan/UBSan reports, and half the compile time of -O2 -g (docs/performance.md).
test-asan: bootstrap
	$(call CONFIGURE,host-asan)
	$(call BUILD,host-asan)
	@ctest --preset host-asan

# Slurm's own daemons (Debian's slurm-wlm and munge) on this machine, in a private network
# namespace: the eval and learn-sweep job arrays of tools/slurm, merged, equal single runs.
test-slurm: build
	@bash tools/bootstrap.sh slurm
	@tests/transport/netns_run.sh bash tests/slurm/test_slurm.sh build/host/tools/cfn

firmware-arm: bootstrap
	$(call CONFIGURE,cortex-m7)
	$(call BUILD,cortex-m7)

test-arm: firmware-arm
	@ctest --preset cortex-m7

# One table, every speed figure against its goal (docs/performance.md); bench-detail prints
# each benchmark's own output.
bench: build
	@python3 tools/bench/bench_table.py build/host

bench-detail: build
	@build/host/tests/firmware/core/bench_core_step
	@build/host/tests/host_sim/physics/bench_physics
	@build/host/tests/host_sim/render/bench_render
	@build/host/host_sim/eval/bench_race
	@build/host/tools/export/bench_nn
	@build/host/host_sim/learn/bench_learn
	@tests/transport/netns_run.sh build/host/tools/bench_sil
	@tests/transport/netns_run.sh build/host/tools/bench_sil --can '$(CAN)'
	@tests/transport/netns_run.sh build/host/tools/bench_udp_roundtrip --out 9 --back 4 --can udp
	@tests/transport/netns_run.sh build/host/tools/bench_udp_roundtrip --out 9 --back 4 --can '$(CAN)'

# The training pipeline (docs/training.md): the perception recipe (tools/train_perception.sh:
# clean flights with perturbed views on red frames, one DAgger round on the network's own
# flights, a round on the generated tracks, then the mean of four seeds' fine-tunes on the
# pilots' flights there, without its offset on gen-val; its EPOCHS0, ROUNDS, EPOCHS, GEN_EPOCHS,
# MEAN_SEEDS, DEBIAS, DROPOUT,
# CAMERA_INPUT, CAMERA_SUPERSAMPLE come from the environment, its PHYSICS from PERCEPTION_PHYSICS),
# shipped in firmware/weights;
# then the CFN learned online (Algorithm 1, cfn learn) and exported, and the CFN learned with
# CFN-flown episodes on the training and the generated tracks, PID2 retuned to 8 m/s as its fast
# teacher (cfn_flown, docs/training.md; committed beside the shipped CFN).
DATA ?= data
# The CFN is learned online (cfn learn, docs/training.md "Online learning"); its calibration
# inputs come from its database D.
LEARN_DROPOUT ?= 0.1
# The flights' physics step (docs/physics.md): the CFN half learns on PHYSICS (the races' default,
# rk3-2ms); the perception recipe's recordings fly PERCEPTION_PHYSICS, rk2-1ms, with which the
# shipped perception network's were flown (tools/train_perception.sh).
PHYSICS ?= rk3-2ms
PERCEPTION_PHYSICS ?= rk2-1ms
train: build
	@mkdir -p $(DATA) firmware/weights/trained
	@PHYSICS=$(PERCEPTION_PHYSICS) bash tools/train_perception.sh build/host/tools/cfn $(DATA) firmware/weights/trained/perception.cfnm \
	  firmware/weights/trained/perception_calib.frames
	@build/host/tools/cfn export --net perception --model firmware/weights/trained/perception.cfnm \
	  --calib firmware/weights/trained/perception_calib.frames --out firmware/weights --blob-out $(DATA)/perception.qmodel
	@build/host/tools/cfn learn --tracks host_sim/tracks/train --dropout $(LEARN_DROPOUT) --waypoints ground-truth --seed 5 --physics $(PHYSICS) \
	  --out $(DATA)/cfn.cfnm --calib-out $(DATA)/cfn_calib.txt --checkpoint-dir $(DATA)/cfn-checkpoints --checkpoint-every 7
	@build/host/tools/cfn export --net cfn --model $(DATA)/cfn.cfnm --calib $(DATA)/cfn_calib.txt --out $(DATA)/weights \
	  --blob-out $(DATA)/cfn.qmodel
	@build/host/tools/cfn learn --tracks host_sim/tracks/gen-train,host_sim/tracks/train --dropout $(LEARN_DROPOUT) \
	  --waypoints ground-truth --episodes 223 --cfn-episodes 108 --exit-copies 3 \
	  --pid2-gains host_sim/pilots/pid2-8.gains --seed 3 --physics $(PHYSICS) --out $(DATA)/cfn_flown.cfnm --calib-out $(DATA)/cfn_flown_calib.txt
	@# The golden vectors come from the compiled-in arrays: build with the new export first.
	$(call BUILD,host)
	@build/host/tools/cfn nn golden
	@echo "perception shipped in firmware/weights (rebuild); the learned CFN is in $(DATA)/weights and $(DATA)/cfn.qmodel"
	@echo "(to ship the CFN: copy $(DATA)/cfn.cfnm and cfn_calib.txt to firmware/weights/models/ and re-export, docs/training.md)"

# The End2End baseline (docs/training.md): PID races with perturbed views, imitation training.
train-end2end: build
	@mkdir -p $(DATA)
	@build/host/tools/cfn end2end record --tracks host_sim/tracks/train --pilot pid1,pid2 --time-limit 20 \
	  --frame-stride 6 --perturbed 1 --out $(DATA)/end2end.ds --calib-out $(DATA)/end2end_calib.ds
	@build/host/tools/cfn end2end train --data $(DATA)/end2end.ds --out $(DATA)/end2end.cfnm --epochs 5 --batch 32

# The results table (docs/results.md): policies whose model file is absent get a row saying so.
eval: build
	@build/host/tools/cfn eval --tracks host_sim/tracks/test \
	  --policy pid1,pid2,cfn-no-buffer=$(DATA)/cfn_no_buffer.cfnm,cfn=$(DATA)/cfn.cfnm,cfn-float=$(DATA)/cfn.cfnm,cfn-flown=$(DATA)/cfn_flown.cfnm:$(DATA)/cfn_flown_calib.txt,end2end=$(DATA)/end2end.cfnm \
	  --cfn-calib $(DATA)/cfn_calib.txt --end2end-calib $(DATA)/end2end_calib.ds \
	  --compare cfn,cfn-float --out out/eval --markdown out/eval/table.md

clean:
	rm -rf build
