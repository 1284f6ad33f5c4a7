#!/usr/bin/env bash
# Debian packages the test suite needs beyond gcc/make/python3: tshark (Wireshark dissector
# tests), clang-14 with its runtime (libFuzzer + ASan/UBSan) and avr-gcc with avr-libc (make
# -C firmware check16, the 16-bit int check), PostgreSQL (the station database tests start a
# private server of their own with initdb + pg_ctl from /usr/lib/postgresql/*/bin) and
# Chromium (the bring-up operator's page, tested in a headless browser through Playwright).
# Installs what is missing when run as root; otherwise says what to install and fails.
set -euo pipefail
need=()
command -v tshark >/dev/null 2>&1 || need+=(tshark)
command -v clang-14 >/dev/null 2>&1 || need+=(clang-14)
command -v avr-gcc >/dev/null 2>&1 || need+=(gcc-avr)
# avr-gcc's C library and headers (<stdint.h>, <limits.h>) come with avr-libc.
[ -e /usr/lib/avr/include/stdint.h ] || need+=(avr-libc)
# libFuzzer's runtime comes with libclang-rt-14-dev; check for the library itself.
ls /usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 \
    || need+=(libclang-rt-14-dev)
ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || need+=(postgresql)
command -v chromium >/dev/null 2>&1 || need+=(chromium)
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
    echo "system-deps: missing Debian packages: ${need[*]}" >&2
    echo "system-deps: install them with: sudo apt-get install -y ${need[*]}" >&2
    exit 1
fi
echo "system-deps: installing ${need[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >&2
apt-get install -y -qq "${need[@]}" >&2
