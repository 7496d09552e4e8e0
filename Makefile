# anyrotor - one Makefile for the host tools, the tests, the benchmarks and
# (through hal/stm32f4/firmware.mk) the Cortex-M images. `make help` lists targets.

CC      ?= cc
BUILD   := build
OUT     := out

# -ffp-contract=off: the float firmware must round the same on x86 and on the
# Cortex-M (no FMA contraction; -O3 vectorises only element-wise work, which
# rounds the same; DESIGN.md section 6); -fno-math-errno lets sqrt be one instruction.
CSTD    := -std=c11 -D_POSIX_C_SOURCE=200809L
WARN    := -Wall -Wextra -Werror -Wshadow -Wvla
FPFLAGS := -ffp-contract=off -fno-math-errno
INC     := -I.
CFLAGS_HOST := $(CSTD) $(WARN) $(FPFLAGS) $(INC) -O3 -g
CFLAGS_SAN  := $(CSTD) $(WARN) $(FPFLAGS) $(INC) -O1 -g -fno-omit-frame-pointer \
               -fsanitize=address,undefined -fno-sanitize-recover=all
LDLIBS  := -lm

# Portable code (model, mixer, firmware, host HAL) and the host simulator.
# firmware/target_main.c is the board's main() and is built only for targets.
LIB_SRC := $(wildcard model/*.c mixer/*.c) \
           $(filter-out firmware/target_main.c,$(wildcard firmware/*.c)) $(wildcard firmware/rc/*.c) \
           $(wildcard firmware/mavlink/*.c) \
           $(wildcard hal/host/*.c) \
           $(filter-out host_sim/anyrotor_main.c,$(wildcard host_sim/*.c))
TEST_SRC  := $(wildcard tests/test_*.c)
TESTLIB_SRC := $(wildcard tests/lib/*.c)
FUZZ_SRC  := $(wildcard tests/fuzz/fuzz_*.c)

HOST_OBJ := $(LIB_SRC:%.c=$(BUILD)/host/obj/%.o)
SAN_OBJ  := $(LIB_SRC:%.c=$(BUILD)/san/obj/%.o)
TESTLIB_OBJ := $(TESTLIB_SRC:%.c=$(BUILD)/san/obj/%.o)

ANYROTOR     := $(BUILD)/anyrotor
ANYROTOR_SAN := $(BUILD)/san/anyrotor
TESTS        := $(TEST_SRC:tests/%.c=$(BUILD)/san/tests/%)
FUZZERS      := $(FUZZ_SRC:tests/fuzz/%.c=$(BUILD)/san/tests/fuzz/%)
BENCH        := $(BUILD)/host/bench

.PHONY: all help sim test bench fuzz clean
.SECONDARY:
all: $(ANYROTOR)

help:
	@echo "make            build the host tool $(ANYROTOR)"
	@echo "make sim        the main job: default airframe, default scenario, results in $(OUT)/"
	@echo "make test       the whole suite (unit, property, CLI, scenario, fuzz, cross/PIL where tools exist)"
	@echo "make bench      measure plant, allocator, fc_step and loop-period speed and image size; print a table"
	@echo "make fuzz       longer libFuzzer campaigns on every parser (needs clang)"
	@echo "make firmware BOARD=b   cross-build build/<b>/anyrotor.elf/.bin/.hex (omnibusf4, netduinoplus2, netduino2)"
	@echo "make firmware-all       cross-build all three boards"
	@echo "make pil        processor-in-the-loop: the netduinoplus2 image in QEMU, in lockstep with the host"
	@echo "make qemu BOARD=b       boot a netduino image in QEMU with its link on TCP port 5760"
	@echo "make bench-target       target instruction counts (QEMU icount) and image sizes"
	@echo "make flash BOARD=b      flash the board image (st-flash, dfu-util or openocd)"
	@echo "make clean      remove $(BUILD)/ and $(OUT)/"

$(BUILD)/host/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_HOST) -MMD -MP -c $< -o $@

$(BUILD)/san/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_SAN) -MMD -MP -c $< -o $@

$(BUILD)/host/libanyrotor.a: $(HOST_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(BUILD)/san/libanyrotor.a: $(SAN_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(ANYROTOR): $(BUILD)/host/obj/host_sim/anyrotor_main.o $(BUILD)/host/libanyrotor.a
	$(CC) $(CFLAGS_HOST) $^ -o $@ $(LDLIBS)

$(ANYROTOR_SAN): $(BUILD)/san/obj/host_sim/anyrotor_main.o $(BUILD)/san/libanyrotor.a
	$(CC) $(CFLAGS_SAN) $^ -o $@ $(LDLIBS)

$(BUILD)/san/libtestlib.a: $(TESTLIB_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && ar rcs $@ $^

$(BUILD)/san/tests/%: $(BUILD)/san/obj/tests/%.o $(BUILD)/san/libtestlib.a $(BUILD)/san/libanyrotor.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_SAN) $^ -o $@ $(LDLIBS)

# Fuzz targets: the standalone mutation driver under the sanitizers (gcc or clang).
$(BUILD)/san/tests/fuzz/%: $(BUILD)/san/obj/tests/fuzz/%.o $(BUILD)/san/obj/tests/fuzz/driver.o $(BUILD)/san/libanyrotor.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_SAN) $^ -o $@ $(LDLIBS)

BENCH_OBJ := $(patsubst %.c,$(BUILD)/host/obj/%.o,$(wildcard tests/bench/*.c))
$(BENCH): $(BENCH_OBJ) $(BUILD)/host/libanyrotor.a
	$(CC) $(CFLAGS_HOST) $^ -o $@ $(LDLIBS)

# Cross builds and PIL (cross toolchain and QEMU are optional on a host).
-include hal/stm32f4/firmware.mk

sim: $(ANYROTOR)
	@sh tests/sim.sh $(ANYROTOR) $(OUT)

test: $(TESTS) $(FUZZERS) $(ANYROTOR_SAN) $(ANYROTOR) $(TEST_EXTRA)
	@rm -f $(BUILD)/san/skipped.txt
	@$(MAKE) --no-print-directory test-extra-prep
	@sh tests/run.sh $(BUILD)/san

.PHONY: test-extra-prep
test-extra-prep: $(TEST_EXTRA_PREP)

bench: $(BENCH) $(ANYROTOR) $(BENCH_EXTRA)
	@$(BENCH)
	@sh tests/bench/alloc_m4/run.sh $(BUILD)
	@sh tests/bench/fc_m4/run.sh $(BUILD)/fc_m4
	@sh tests/bench/rc_m4/run.sh $(BUILD)/rc_m4
	@sh tests/bench/loop_m4/run.sh $(BUILD)/loop_m4

fuzz:
	@sh tests/fuzz/libfuzzer.sh

clean:
	rm -rf $(BUILD) $(OUT)

-include $(HOST_OBJ:.o=.d) $(SAN_OBJ:.o=.d) $(wildcard $(BUILD)/san/obj/tests/*.d $(BUILD)/san/obj/tests/*/*.d $(BUILD)/host/obj/tests/*/*.d)
