/* vireskill.h on its own, as C11: no C++ leaks into the public C header. */
#include "vireskill/vireskill.h"

int vsk_header_compiles_as_c(void);
int vsk_header_compiles_as_c(void) {
  vsk_skill_store_options o = VSK_SKILL_STORE_OPTIONS_INIT;
  vsk_environment_vtable v = VSK_ENVIRONMENT_VTABLE_INIT;
  vsk_run_options r = VSK_RUN_OPTIONS_INIT;
  return (int)(o.struct_size + v.struct_size + r.struct_size) + VSK_VERSION_NUMBER;
}
