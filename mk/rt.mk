# The Cortex-M4F boards' run-time helper replacements (firmware/ports/common/
# rt_helpers.c, in every board's image through mk/board.mk's
# BOARD_COMMON_SRC; docs/firmware-m4.md, "Flash"). Their cmocka test
# tests/c/test_rt_helpers.c is one of mk/core.mk's CORE_TESTS (built per
# precision under ASan/UBSan, run by core-tests); it links the helpers'
# source besides, and finds their header through the target-specific flags.
RT_HELPERS_SRC := firmware/ports/common/rt_helpers.c
define rt_helpers_test
$(BUILD)/tests/$(1)/test_rt_helpers: $(call obj_of,san-$(1),$(RT_HELPERS_SRC))
$(call obj_of,san-$(1),tests/c/test_rt_helpers.c): CFG_san-$(1) += -Ifirmware/ports/common
endef
$(foreach p,double float,$(eval $(call rt_helpers_test,$(p))))
