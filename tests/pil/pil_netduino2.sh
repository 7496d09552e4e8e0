#!/bin/sh
# tests/pil/pil_netduino2.sh - netduino2 (STM32F205, Cortex-M3, soft float) image in QEMU:
# boots, 200 lockstep frames (soft-float duties still bit-identical to the host's), icount
# cost measurement at 120 MHz, HardFault disarm and reboot.
. tests/pil/lib.inc
need_tools "PIL netduino2 (Cortex-M3) in QEMU" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images pil-host)"; finish; }
mkdir -p "$top/pil"
# TIM kernel = 2 x APB1 = 2 x 120/4 MHz = 60 MHz; 400 Hz needs /3 -> 20 MHz: 1000 us = 20000 ticks.
timeout -s KILL 120 "$top/host/pil_host" --machine netduino2 --elf "$top/netduino2/anyrotor.elf" \
    --board netduino2 --frames 200 --icount 0 --fault-test 20000 --timeout 90 \
    --log "$top/pil/qemu-netduino2.log"
