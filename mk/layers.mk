# One-way layers of the firmware (tools/check_layers.py, tools/layers.toml):
# over the symbol tables of the core's and the application's objects of one
# configuration (fw-float, the POSIX firmware's), no two objects use each
# other's symbols (the context object `app` aside), no object uses one of a
# higher layer, and each part of the application's context is written only
# by its owner (the table in firmware/app/app_ctx.h), also through a call
# that hands it to a pointer-to-non-const parameter (the prototypes of
# firmware/app, firmware/src and the public headers). What tools/layers.toml
# lists under [expected] is reported as known; anything else fails.

LAYER_OBJS := $(call obj_of,fw-float,$(CORE_SRC) $(FW_APP_SRC))

.PHONY: layer-check
layer-check: $(LAYER_OBJS) tools/check_layers.py tools/layers.toml
	@python3 tools/check_layers.py --config tools/layers.toml --ctx firmware/app/app_ctx.h \
	  --src-dir firmware/app --src-dir firmware/src --header-dir firmware/include $(LAYER_OBJS)

C_CHECKS += layer-check
