/* What the C ABI tests share: pass / fail counting that shows the library's
 * last error, and the task the C world (examples/c_host/c_world.h) solves. */
#ifndef VIRESKILL_TESTS_CAPI_CHECK_H
#define VIRESKILL_TESTS_CAPI_CHECK_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vireskill/vireskill.h"

static int passed = 0, failed = 0;
#define CHECK(cond)                                                                               \
  do {                                                                                            \
    if (cond) {                                                                                   \
      ++passed;                                                                                   \
    } else {                                                                                      \
      ++failed;                                                                                   \
      fprintf(stderr, "%s:%d: CHECK(%s) failed; last error: %s\n", __FILE__, __LINE__, #cond,     \
              vsk_last_error_message());                                                          \
    }                                                                                             \
  } while (0)
#define HAS(text, part) ((text) != NULL && strstr((text), (part)) != NULL)
/* CHECK that also shows the JSON a failed expectation was about. */
#define CHECK_JSON(cond, json)                                                  \
  do {                                                                          \
    int before_ = failed;                                                       \
    CHECK(cond);                                                                \
    if (failed != before_) fprintf(stderr, "  json: %.600s\n", (json) ? (json) : "(null)"); \
  } while (0)

/* The last-iteration overall rate of `strategy` in a report (its table's "overall" row). */
static inline double last_rate(const char* report, const char* strategy) {
  const char* row = strstr(report, "\"group\":\"overall\"");
  if (!row) return -1.0;
  char key[96];
  snprintf(key, sizeof key, "\"%s\":", strategy);
  const char* at = strstr(row, key);
  return at ? strtod(at + strlen(key), NULL) : -1.0;
}

static const char* kTask =
    "{\"id\": \"c/block_on_plate\", \"description\": \"put the red block on the plate\", \"suite\": \"c\", "
    "\"group\": \"object\"}";

/* ViReSkill and Retry on kTask, one round of two iterations and two trials, into
 * DIR/<name><seed>: the report (vsk_free it), or NULL with the error printed. */
static inline char* train_vireskill_and_retry(const char* dir, const char* name, int seed, const vsk_run_options* o) {
  char config[2048];
  snprintf(config, sizeof config,
           "{\"strategies\": [\"vireskill\", \"retry\"], \"tasks\": [%s], \"out\": \"%s/%s%d\", \"rounds\": 1, "
           "\"iterations\": 2, \"trials\": 2, \"seed\": %d, \"fresh\": true}",
           kTask, dir, name, seed, seed);
  char* report = NULL;
  if (vsk_train(&report, config, o) != VSK_OK) {
    fprintf(stderr, "vsk_train: %s\n", vsk_last_error_message());
    return NULL;
  }
  return report;
}

#endif /* VIRESKILL_TESTS_CAPI_CHECK_H */
