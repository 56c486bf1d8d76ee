/* The C ABI's skill store by PostgreSQL URL, against ctest's test server
 * (VIRESKILL_TEST_POSTGRES): two handles on one memory (two hosts, as the
 * server sees them), snapshots, trials, export, and the typed errors of a
 * bad schema name, a missing memory and a dead server. C11, -Werror. */
#define _POSIX_C_SOURCE 200809L /* getpid */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "vireskill/vireskill.h"

static const char* kSkill =
    "{\"task_id\": \"c/drawer\", \"task_description\": \"open the top drawer\", \"plan\": [\"grasp the top "
    "drawer handle\", \"move the gripper back 20cm\", \"open gripper\"], \"code\": []}";

static int open_store(vsk_skill_store** out, const char* url, int create) {
  vsk_skill_store_options o = VSK_SKILL_STORE_OPTIONS_INIT;
  o.path = url;
  o.create_if_missing = create;
  return vsk_skill_store_create_sql(out, &o);
}

int main(int argc, char** argv) {
  const char* dir = argc > 1 ? argv[1] : ".";
  const char* server = getenv("VIRESKILL_TEST_POSTGRES");
  if (!server || !*server) {
    fprintf(stderr, "VIRESKILL_TEST_POSTGRES is not set: run through ctest (its fixture starts PostgreSQL)\n");
    return 1;
  }
  char url[1024];
  snprintf(url, sizeof url, "%s&schema=capi_%d", server, (int)getpid());

  vsk_skill_store* a = NULL;
  vsk_skill_store* b = NULL;
  CHECK(open_store(&b, url, 0) == VSK_ENOTFOUND); /* nothing there yet, and not created */
  CHECK(open_store(&a, url, 1) == VSK_OK);
  CHECK(open_store(&b, url, 0) == VSK_OK);
  int32_t version = 0;
  CHECK(vsk_skill_store_put(&version, a, kSkill, 2) == VSK_OK && version == 1);
  char* json = NULL;
  CHECK(vsk_skill_store_snapshot(&json, b, 1) == VSK_OK && !strstr(json, "c/drawer"));
  vsk_free(json);
  CHECK(vsk_skill_store_snapshot(&json, b, 2) == VSK_OK && strstr(json, "\"c/drawer\"") != NULL);
  vsk_free(json);
  CHECK(vsk_skill_store_record_trial(b, "c/drawer", 1, 1, "seed:1") == VSK_OK);
  CHECK(vsk_skill_store_record_trial(a, "c/drawer", 1, 1, "seed:1") == VSK_OK); /* the same trial: counted once */
  CHECK(vsk_skill_store_history(&json, a, "c/drawer") == VSK_OK && strstr(json, "\"trials\":1") != NULL);
  vsk_free(json);
  char path[1024];
  snprintf(path, sizeof path, "%s/capi_postgres.jsonl", dir);
  CHECK(vsk_skill_store_export(&json, b, path, 0) == VSK_OK && strstr(json, "\"records\":1") != NULL);
  vsk_free(json);
  vsk_skill_store_destroy(a);
  vsk_skill_store_destroy(b);

  vsk_skill_store* bad = NULL;
  snprintf(url, sizeof url, "%s&schema=no-dashes", server);
  CHECK(open_store(&bad, url, 1) == VSK_EINVAL && bad == NULL);
  CHECK(strstr(vsk_last_error_message(), "schema") != NULL);
  CHECK(open_store(&bad, "postgresql:///vireskill_test?host=/nonexistent-vireskill-socket", 1) == VSK_EIO);
  CHECK(strstr(vsk_last_error_message(), "cannot connect") != NULL);
  (void)kTask; /* check.h's task is for the world tests */
  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
