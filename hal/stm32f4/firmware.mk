# hal/stm32f4/firmware.mk - cross builds of the Cortex-M images, flashing, PIL.
# Included by the top Makefile. Needs arm-none-eabi-gcc + newlib (Debian:
# gcc-arm-none-eabi libnewlib-arm-none-eabi); PIL needs qemu-system-arm.
#
#   make firmware BOARD=omnibusf4|netduinoplus2|netduino2 [AIRFRAME=firmware/airframes/x.af]
#       -> build/<board>/anyrotor.elf .bin .hex .map and a size report (size.txt); the
#          airframe built in (flown when the parameter store holds none) is AIRFRAME,
#          else the board file's BOARD_DEFAULT_AIRFRAME
#   make firmware-all          all three boards
#   make flash BOARD=b         st-flash, else dfu-util, else openocd (whichever exists)
#   make pil                   the PIL tests against QEMU netduinoplus2/netduino2: link (semihosting,
#                              USART) and flight (anyrotor pil against anyrotor fly, bit for bit)
#   make qemu BOARD=b          boot the image in QEMU, link on a TCP port (interactive)

BOARD      ?= omnibusf4
FW_BOARDS  := omnibusf4 netduinoplus2 netduino2
CROSS      ?= arm-none-eabi-
FW_CC      := $(CROSS)gcc
FW_OBJCOPY := $(CROSS)objcopy
FW_SIZE    := $(CROSS)size
FW_HAVE_CC := $(shell command -v $(FW_CC) 2>/dev/null)
FW_HAVE_QEMU := $(shell command -v qemu-system-arm 2>/dev/null)

FW_CPU_M4F := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
FW_CPU_M3  := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
FW_OPT     ?= -O2   # speed: the flown image meets fc_step 8 k for the octo in saturated periods too; FW_OPT=-Os saves ~18 KB of the 128 KB
# Link-time optimisation: cross-module inlining and dead-code removal, ~4 KB of
# the F405 image. It changes no rounding (-ffp-contract=off holds per function).
# The per-function stack report (-fstack-usage) then comes from the link:
# build/<board>/anyrotor.elf.ltrans0.ltrans.su, frames as finally inlined.
FW_LTO     ?= -flto -flto-partition=one

# Code off the control path is built for size and outside LTO (which would
# inline it into -O2 callers): the MAVLink vehicle, the RC decoders (a byte at
# a time, between periods), the link services and the airframe parser (boot,
# upload), and the HAL's boot-time and rare drivers (clocks, flash and the
# parameter store, the fault handler, pins, start-up, the semihosting link).
# See the README's figures for what it saves of the 128 KB.
FW_SIZE_SRC := firmware/mavlink/% firmware/rc/% firmware/link_service.c model/airframe.c firmware/params.c firmware/bench_mode.c \
               firmware/link_frame.c firmware/settings.c firmware/imu_mount.c \
               hal/stm32f4/clock.c hal/stm32f4/flash.c hal/stm32f4/param_store.c hal/stm32f4/fault.c \
               hal/stm32f4/board_pins.c hal/stm32f4/startup.c hal/stm32f4/link_semihost.c
FW_OPT_OF = $(if $(filter $(FW_SIZE_SRC),$<),-Os -fno-lto)

# Same warnings and float rules as the host build; size-optimised; every
# function and object in its own section so --gc-sections drops what is unused.
FW_CFLAGS  := -std=c11 $(WARN) -ffp-contract=off -fno-math-errno $(FW_OPT) $(FW_LTO) -g3 \
              -ffunction-sections -fdata-sections -fno-common -fno-strict-aliasing \
              -fstack-usage -I.
# No crt0, newlib-nano for memcpy/memset only, no heap (nothing calls malloc;
# the link fails if something pulls in _sbrk).
FW_LDFLAGS := $(FW_OPT) $(FW_LTO) -fstack-usage -nostartfiles --specs=nano.specs -Wl,--gc-sections -Llinker \
              -Wl,--no-warn-rwx-segments -Wl,--print-memory-usage
FW_LIBS    := -Wl,--start-group -lc -lm -lgcc -Wl,--end-group

FW_SRC := $(wildcard hal/stm32f4/*.c) $(wildcard firmware/*.c) $(wildcard model/*.c mixer/*.c)
FW_SRC += $(wildcard firmware/rc/*.c)
FW_SRC += $(wildcard firmware/mavlink/*.c)

# board name -> linker script, CPU flags
FW_LD_omnibusf4      := stm32f405
FW_LD_netduinoplus2  := stm32f405
FW_LD_netduino2      := stm32f205
FW_CPU_omnibusf4     := $(FW_CPU_M4F)
FW_CPU_netduinoplus2 := $(FW_CPU_M4F)
FW_CPU_netduino2     := $(FW_CPU_M3)
# Per-image configuration (values, read as constants; model/config.h, hal/include/hal.h):
# the F405 images hold at most 8 rotors (omnibusf4 wires 6 ESC outputs, the
# netduino boards 8), which keeps an octo inside 16 KB of RAM; the F205
# (Cortex-M3, no FPU) runs the fixed-point mixer and keeps 12 rotors (128 KB SRAM);
# the float images hold no fixed-point mixer state (AR_FIXED_MAX_ROTORS=1).
# The MAVLink vehicle's output queue is 512 B on the boards (2 KB on the host):
# its UART takes what it queued every period; its mission holds 16 items on
# the F405 (64 on the host and the F205): 1.5 KB of the 32 KB RAM budget.
FW_DEFS_omnibusf4     := -DAR_MAX_ROTORS=8 -DAR_FIXED_MAX_ROTORS=1 -DHAL_ESC_MAX=8 -DMAV_OUT_CAP=512 -DMAV_MISSION_MAX=16
FW_DEFS_netduinoplus2 := -DAR_MAX_ROTORS=8 -DAR_FIXED_MAX_ROTORS=1 -DHAL_ESC_MAX=8 -DMAV_OUT_CAP=512 -DMAV_MISSION_MAX=16
FW_DEFS_netduino2     := -DAR_MIXER_FIXED=1 -DHAL_ESC_MAX=8 -DMAV_OUT_CAP=512

# The airframe built into an image: AIRFRAME=..., else the board file's default.
FW_AF_DEFAULT = $(shell sed -n 's/.*BOARD_DEFAULT_AIRFRAME "\(.*\)".*/\1/p' hal/boards/$(1).h)

define FW_BOARD_RULES
FW_AF_$(1) := $$(if $$(AIRFRAME),$$(AIRFRAME),$$(call FW_AF_DEFAULT,$(1)))
FW_OBJ_$(1) := $$(FW_SRC:%.c=$$(BUILD)/$(1)/obj/%.o) $$(BUILD)/$(1)/obj/airframe_default.o
# airframe.path changes only when the choice does: the image is rebuilt then
FW_AF_STAMP_$(1) := $$(shell mkdir -p $$(BUILD)/$(1) && (echo '$$(FW_AF_$(1))' | cmp -s - $$(BUILD)/$(1)/airframe.path || \
                      echo '$$(FW_AF_$(1))' > $$(BUILD)/$(1)/airframe.path))

$$(BUILD)/$(1)/obj/airframe_default.o: hal/stm32f4/airframe_default.S $$(FW_AF_$(1)) $$(BUILD)/$(1)/airframe.path
	@mkdir -p $$(dir $$@)
	@test -f '$$(FW_AF_$(1))' || { echo "AIRFRAME=$$(FW_AF_$(1)): no such file"; exit 1; }
	$$(FW_CC) $$(FW_CPU_$(1)) -DAF_PATH='"$$(abspath $$(FW_AF_$(1)))"' -c $$< -o $$@

$$(BUILD)/$(1)/obj/%.o: %.c
	@mkdir -p $$(dir $$@)
	$$(FW_CC) $$(FW_CPU_$(1)) $$(FW_CFLAGS) $$(FW_OPT_OF) $$(FW_DEFS_$(1)) -DBOARD_HEADER='"hal/boards/$(1).h"' -MMD -MP -c $$< -o $$@

$$(BUILD)/$(1)/anyrotor.elf: $$(FW_OBJ_$(1)) linker/$$(FW_LD_$(1)).ld linker/stm32_sections.ld
	$$(FW_CC) $$(FW_CPU_$(1)) $$(FW_LDFLAGS) -T linker/$$(FW_LD_$(1)).ld \
	    -Wl,-Map=$$(BUILD)/$(1)/anyrotor.map $$(FW_OBJ_$(1)) $$(FW_LIBS) -o $$@ > $$(BUILD)/$(1)/memory.txt
	@cat $$(BUILD)/$(1)/memory.txt

$$(BUILD)/$(1)/anyrotor.bin: $$(BUILD)/$(1)/anyrotor.elf
	$$(FW_OBJCOPY) -O binary $$< $$@

$$(BUILD)/$(1)/anyrotor.hex: $$(BUILD)/$(1)/anyrotor.elf
	$$(FW_OBJCOPY) -O ihex $$< $$@

$$(BUILD)/$(1)/size.txt: $$(BUILD)/$(1)/anyrotor.elf
	$$(FW_SIZE) -A -d $$< > $$@.tmp && $$(FW_SIZE) -B -d $$< >> $$@.tmp && mv $$@.tmp $$@

fw-$(1): $$(BUILD)/$(1)/anyrotor.elf $$(BUILD)/$(1)/anyrotor.bin $$(BUILD)/$(1)/anyrotor.hex $$(BUILD)/$(1)/size.txt

-include $$(FW_OBJ_$(1):.o=.d)
endef

ifneq ($(FW_HAVE_CC),)
$(foreach b,$(FW_BOARDS),$(eval $(call FW_BOARD_RULES,$(b))))
endif

.PHONY: firmware firmware-all flash pil qemu fw-check-cc fw-images pil-host $(FW_BOARDS:%=fw-%)

fw-check-cc:
	@if [ -z "$(FW_HAVE_CC)" ]; then \
	  echo "$(FW_CC) not found: install the cross toolchain (Debian: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)"; \
	  exit 1; fi
	@case " $(FW_BOARDS) " in *" $(BOARD) "*) ;; \
	  *) echo "unknown BOARD=$(BOARD); boards: $(FW_BOARDS)"; exit 1;; esac

firmware: fw-check-cc
	@$(MAKE) --no-print-directory fw-$(BOARD)
	@echo "== build/$(BOARD)/anyrotor.elf (Berkeley size: text = flash code+rodata, data = flash+RAM, bss = RAM)"
	@$(FW_SIZE) -B -d $(BUILD)/$(BOARD)/anyrotor.elf

firmware-all: fw-check-cc
	@$(MAKE) --no-print-directory $(FW_BOARDS:%=fw-%)
	@$(FW_SIZE) -B -d $(FW_BOARDS:%=$(BUILD)/%/anyrotor.elf)

fw-images: $(if $(FW_HAVE_CC),$(FW_BOARDS:%=fw-%))

# Flashing: st-flash (ST-LINK) writes the hex; dfu-util needs the board in its
# ROM bootloader (BOOT0 high) and writes the bin at 0x08000000; openocd
# programs the elf over ST-LINK. The parameter sectors are not in any of them.
flash: firmware
	@img=$(BUILD)/$(BOARD); \
	if command -v st-flash >/dev/null 2>&1; then \
	  st-flash --reset --format ihex write $$img/anyrotor.hex; \
	elif command -v dfu-util >/dev/null 2>&1; then \
	  dfu-util -a 0 -d 0483:df11 -s 0x08000000:leave -D $$img/anyrotor.bin; \
	elif command -v openocd >/dev/null 2>&1; then \
	  openocd -f interface/stlink.cfg -f target/$(if $(filter netduino2,$(BOARD)),stm32f2x,stm32f4x).cfg \
	    -c "program $$img/anyrotor.elf verify reset exit"; \
	else \
	  echo "no flashing tool: install stlink-tools (st-flash), dfu-util or openocd"; exit 1; \
	fi

# The host side of the PIL tests: a small C program on the same link code.
PIL_HOST := $(BUILD)/host/pil_host
pil-host: $(PIL_HOST)
$(PIL_HOST): tests/pil/pil_host.c firmware/link_frame.c firmware/link_frame.h host_sim/pil_link.c host_sim/pil_link.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_HOST) tests/pil/pil_host.c firmware/link_frame.c host_sim/pil_link.c -o $@ $(LDLIBS)

# The host side of the standalone-loop test (tests/pil/board_loop.sh).
BOARD_HOST := $(BUILD)/host/board_host
$(BOARD_HOST): tests/pil/board_host.c firmware/link_frame.c firmware/link_frame.h firmware/cmd_source.c host_sim/pil_link.c host_sim/pil_link.h firmware/link_service.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_HOST) tests/pil/board_host.c firmware/link_frame.c firmware/cmd_source.c host_sim/pil_link.c -o $@ $(LDLIBS)

pil: fw-check-cc pil-host $(ANYROTOR)
	@$(MAKE) --no-print-directory fw-netduinoplus2 fw-netduino2
	@sh tests/pil/pil_semihost.sh $(BUILD)
	@sh tests/pil/pil_echo.sh $(BUILD)
	@sh tests/pil/pil_flight.sh $(BUILD)

# Interactive: QEMU with the link USART on TCP port 5760 (connect with e.g. nc).
qemu: firmware
	@case "$(BOARD)" in netduino*) ;; *) echo "QEMU models netduinoplus2 and netduino2 only"; exit 1;; esac
	timeout 600 qemu-system-arm -M $(BOARD) -nographic -monitor none \
	  -chardev socket,id=link,host=127.0.0.1,port=5760,server=on,wait=on -serial chardev:link \
	  -kernel $(BUILD)/$(BOARD)/anyrotor.elf

# make test: the host side always; the images where the cross compiler exists.
TEST_EXTRA += pil-host $(BOARD_HOST) fw-images

# make bench: target cost in instructions (QEMU -icount shift=3, 8 ns per instruction: SysTick
# ticks at 168 MHz resolve 0.74 instruction) and the image sizes. Not a test.
.PHONY: bench-target
bench-target: $(ANYROTOR)
	@if [ -n "$(FW_HAVE_CC)" ] && [ -n "$(FW_HAVE_QEMU)" ]; then \
	  $(MAKE) --no-print-directory fw-images pil-host >/dev/null && mkdir -p $(BUILD)/pil && \
	  echo "== target (QEMU, icount): cost of the link echo step and of hal_spin(n) = 2n instructions" && \
	  for b in netduinoplus2 netduino2; do \
	    timeout -s KILL 60 $(PIL_HOST) --machine $$b --elf $(BUILD)/$$b/anyrotor.elf --frames 200 \
	      --icount 3 --link semihost --timeout 45 --log $(BUILD)/pil/bench-$$b.log | grep -E '^# (board|echo step|hal_spin)'; \
	  done; \
	  echo "== PIL link throughput (lockstep exchanges of ~100-byte frames each way, wall clock, no icount)" && \
	  timeout -s KILL 60 $(PIL_HOST) --machine netduinoplus2 --elf $(BUILD)/netduinoplus2/anyrotor.elf --frames 10 \
	    --link semihost --rate 10000 --timeout 45 --log $(BUILD)/pil/bench-rate-sh.log | sed -n 's/^# rate: /semihosting: /p'; \
	  timeout -s KILL 60 $(PIL_HOST) --machine netduinoplus2 --elf $(BUILD)/netduinoplus2/anyrotor.elf --frames 10 \
	    --link usart --rate 300 --timeout 45 --log $(BUILD)/pil/bench-rate-usart.log | sed -n 's/^# rate: /USART1:      /p'; \
	  echo "== fc_step in the target image (anyrotor pil, hover 8 s at 1 kHz, QEMU -icount 3; FW_OPT=$(strip $(FW_OPT)); netduino2: fixed-point mixer)"; \
	  printf '%-14s %-8s %-6s %9s %9s %9s  %-22s %s\n' board airframe mixer "insn min" "insn mean" "insn max" "RAM static+stack" "vs SITL"; \
	  for b in netduinoplus2 netduino2; do for a in quad_x octo_x; do \
	    timeout -s KILL 120 $(ANYROTOR) pil --board $$b --airframe firmware/airframes/$$a.af --scenario hover \
	      --duration 8 --icount 3 --timeout 100 2>/dev/null | awk -v b=$$b -v a=$$a ' \
	      /fc_step instructions/ { mn = $$4; me = $$6; mx = $$8 } \
	      /target RAM/ { ram = $$3 "+" $$7 " = " $$12 " B" } \
	      /ESC commands vs SITL/ { id = $$5 } \
	      /^  mixer  / { mix = $$2 } \
	      END { printf "%-14s %-8s %-6s %9s %9s %9s  %-22s %s\n", b, a, (mix == "" ? "float" : mix), mn, me, mx, ram, id }'; \
	  done; done; \
	  echo "== the board's loop period in HITL (loop body + ESC write; anyrotor hitl, hover 2 s, QEMU -icount 3)"; \
	  for r in 1000 8000; do for a in quad_x octo_x; do \
	    printf '%-8s %5s Hz  ' $$a $$r; \
	    timeout -s KILL 120 $(ANYROTOR) hitl --board netduinoplus2 --airframe firmware/airframes/$$a.af --scenario hover \
	      --duration 2 --rate-hz $$r --icount 3 --timeout 100 2>/dev/null | sed -n 's/^  period instructions *//p'; \
	  done; done; \
	  echo "== image sizes (text = flash, bss = static RAM)"; \
	  $(FW_SIZE) -B -d $(FW_BOARDS:%=$(BUILD)/%/anyrotor.elf); \
	else \
	  echo "SKIPPED: target benchmarks (arm-none-eabi-gcc / qemu-system-arm not found)"; \
	fi
BENCH_EXTRA += bench-target
