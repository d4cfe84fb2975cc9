#!/bin/sh
# Runs the HIL test binaries given as arguments on SocketCAN, one after the other.
#
# `cargo xtask hil` calls it as the command of the throwaway VM (`vng --exec`), or on the
# host when the host has vcan. It creates vcan0 and vcan1 when they are missing (needs root
# and the vcan module), loads the slcan module when a `slcand_*` test is among them (the test
# attaches the firmware image with slcand itself; needs root), prints the marker line `hil: vcan ready` that xtask times the VM boot
# by, runs every binary even when one fails, and exits non-zero if any failed.
#
# usage: sh tests/hil/run.sh TEST_BINARY...
set -u

if [ "$#" -eq 0 ]; then
    echo "hil: no test binaries given" >&2
    exit 2
fi

for ifc in vcan0 vcan1; do
    if [ ! -e "/sys/class/net/$ifc" ]; then
        if ! { modprobe vcan && ip link add dev "$ifc" type vcan; }; then
            echo "hil: cannot create $ifc (needs root and the vcan kernel module)" >&2
            exit 3
        fi
    fi
    if ! ip link set up "$ifc"; then
        echo "hil: cannot bring $ifc up" >&2
        exit 3
    fi
done
for bin in "$@"; do
    case "$(basename "$bin")" in
    slcand_*)
        if [ ! -e /sys/module/slcan ] && ! modprobe slcan; then
            echo "hil: cannot load the slcan kernel module (needs root; $bin attaches slcan0)" >&2
            exit 3
        fi
        ;;
    esac
done
echo "hil: vcan ready ($(cat /proc/sys/kernel/osrelease), $(nproc) cpus)"

failed=""
count=0
for bin in "$@"; do
    count=$((count + 1))
    echo "hil: running $bin"
    if ! "$bin"; then
        failed="$failed $bin"
    fi
done

if [ -n "$failed" ]; then
    echo "hil: FAILED:$failed" >&2
    exit 1
fi
echo "hil: all $count test binaries passed"
