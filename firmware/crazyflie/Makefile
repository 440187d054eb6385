# SPDX-License-Identifier: MIT
# The Crazyflie 2.x firmware (cf2) with the nasrl policy controller, built out of tree:
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware [POLICY=/path/to/policy.h]
# CRAZYFLIE_BASE is a checkout of bitcraze/crazyflie-firmware (git clone --recursive, tag 2026.08);
# POLICY a header written by nasrl::deploy::export_c_header (default: the main job's export).
# The firmware is built in ./build (build/cf2.elf, build/cf2.bin); `make cload` flashes it by radio.
CRAZYFLIE_BASE ?= $(error set CRAZYFLIE_BASE to a crazyflie-firmware checkout)
POLICY ?= $(CURDIR)/../../docs/main_job/policy.h

OOT := $(CURDIR)
OOT_CONFIG := $(CURDIR)/app-config

NASRL_POLICY_HEADER := $(abspath $(POLICY))
NASRL_POLICY_NAME := $(shell sed -n '1s|^/\* \([A-Za-z_][A-Za-z0-9_]*\): policy exported by nasrl.*|\1|p' '$(NASRL_POLICY_HEADER)' 2>/dev/null)
ifeq ($(NASRL_POLICY_NAME),)
$(error $(NASRL_POLICY_HEADER): not a header written by export_c_header (no '/* NAME: policy exported by nasrl' first line))
endif
NASRL_POLICY_MACRO := $(shell echo '$(NASRL_POLICY_NAME)' | tr a-z A-Z)
export NASRL_POLICY_HEADER NASRL_POLICY_NAME NASRL_POLICY_MACRO

include $(abspath $(CRAZYFLIE_BASE))/tools/make/oot.mk
