# MPC loops of the core library (CORE_MPC_SRC, model.c; the
# core's build and cmocka tests are in mk/core.mk). This fragment checks the
# static-memory budget of docs/memory.md:
#
#   make mpc-sizes   sizeof of the controller and its parts, for the firmware
#                    build (arm-none-eabi-gcc, float, FW_SIZES) and the host
#                    builds; fails when the firmware controller exceeds
#                    MPC_RAM_BUDGET bytes.

MPC_RAM_BUDGET := 32768
MPC_SIZES_DIR  := $(BUILD)/mpc-sizes
MPC_SIZE_TYPES := controller:auvmpc_controller_t qp_problem:auvmpc_qp_problem_t \
                  qp_workspace:auvmpc_qp_workspace_t qp_info:auvmpc_qp_info_t \
                  settings:auvmpc_settings_t scratch:auvmpc_mpc_scratch_t cache:auvmpc_mpc_cache_t

# One object per type, so that nm -S reports its size: no program has to run
# on the target.
$(MPC_SIZES_DIR)/sizes.c: mk/mpc.mk
	@mkdir -p $(@D)
	@{ echo '#include "auvmpc/mpc.h"'; \
	   for t in $(MPC_SIZE_TYPES); do echo "$${t#*:} auvmpc_size_$${t%%:*};"; done; } > $@

$(MPC_SIZES_DIR)/arm-float.o: $(MPC_SIZES_DIR)/sizes.c | $(STAMPS)/sysdeps
	$(ARM_CC) $(ARM_CFLAGS) -fno-common $(CORE_INC) $(DEPFLAGS) -c $< -o $@
$(MPC_SIZES_DIR)/host-double.o: $(MPC_SIZES_DIR)/sizes.c | $(STAMPS)/sysdeps
	$(HOST_CC) -std=c99 -fno-common $(CORE_INC) $(DEPFLAGS) -c $< -o $@
$(MPC_SIZES_DIR)/host-double-fw.o: $(MPC_SIZES_DIR)/sizes.c | $(STAMPS)/sysdeps
	$(HOST_CC) -std=c99 -fno-common $(CORE_INC) $(FW_SIZES) $(DEPFLAGS) -c $< -o $@

# nm -S prints "addr size type name"; sizes are hexadecimal.
define mpc_print_sizes
	@nm -S $(2) | grep " auvmpc_size_" | while read -r _ size _ name; do \
	  printf '  %-14s %7d B\n' "$${name#auvmpc_size_}" "$$((16#$$size))"; done | sort -k2 -n -r | \
	  sed '1i $(1)'
endef

.PHONY: mpc-sizes
mpc-sizes: $(MPC_SIZES_DIR)/arm-float.o $(MPC_SIZES_DIR)/host-double.o $(MPC_SIZES_DIR)/host-double-fw.o
	$(call mpc_print_sizes,firmware: Cortex-M4F float FW_SIZES,$(MPC_SIZES_DIR)/arm-float.o)
	$(call mpc_print_sizes,host double FW_SIZES,$(MPC_SIZES_DIR)/host-double-fw.o)
	$(call mpc_print_sizes,host double default sizes,$(MPC_SIZES_DIR)/host-double.o)
	@bytes=$$(( 16#$$(nm -S $(MPC_SIZES_DIR)/arm-float.o | awk '$$4 == "auvmpc_size_controller" {print $$2}') )); \
	 if [ "$$bytes" -gt $(MPC_RAM_BUDGET) ]; then \
	   echo "mpc-sizes: firmware controller is $$bytes B, over the $(MPC_RAM_BUDGET) B budget"; exit 1; \
	 else echo "mpc-sizes: firmware controller $$bytes B <= $(MPC_RAM_BUDGET) B budget"; fi

C_CHECKS += mpc-sizes
