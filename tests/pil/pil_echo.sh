#!/bin/sh
# tests/pil/pil_echo.sh - netduinoplus2 (Cortex-M4F) image in QEMU: 1000 link frames in lockstep,
# decoder counters, icount cost measurement, parameter store, HardFault disarm and reboot.
# See tests/pil/pil_host.c for what each check compares against.
. tests/pil/lib.inc
need_tools "PIL echo, netduinoplus2 in QEMU" arm-none-eabi-gcc qemu-system-arm
need_images || { bad "images build (make fw-images pil-host)"; finish; }
mkdir -p "$top/pil"
# pil_host bounds QEMU itself (timeout -s KILL, process group killed at the end);
# the outer timeout bounds pil_host.
# Disarmed compare value: TIM2/TIM3 kernel = 2 x APB1 = 2 x 168/4 MHz = 84 MHz;
# 400 Hz PWM needs prescaler /4 -> 21 MHz, so 1000 us = 21000 ticks.
timeout -s KILL 150 "$top/host/pil_host" --machine netduinoplus2 --elf "$top/netduinoplus2/anyrotor.elf" \
    --board netduinoplus2 --frames 1000 --icount 0 --fault-test 21000 --timeout 120 \
    --log "$top/pil/qemu-netduinoplus2.log"
