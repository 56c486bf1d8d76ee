/* A small tabletop world written in C against vsk_environment_vtable: a red
 * block and a plate on a table, a gripper that teleports along the waypoints
 * it is given, grasps what is within 3 cm of its fingertips when it closes,
 * and drops what it holds onto whatever is below. Success: the block rests on
 * the plate. Used by examples/c_host and the C ABI tests (tests/capi). */
#ifndef VIRESKILL_EXAMPLES_C_WORLD_H
#define VIRESKILL_EXAMPLES_C_WORLD_H

#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "vireskill/vireskill.h"

typedef struct c_box {
  const char* name;
  double min[3], max[3];
  int movable;
} c_box;

typedef struct c_world {
  c_box boxes[2]; /* 0: red block, 1: plate */
  double ee[3];
  double gripper; /* 1 open, 0 closed */
  int held;       /* index of the held box, -1 none */
  char json[8192];
  char error[256];
  int fail_reset;      /* test hook: reset fails with code 42 */
  int malformed_reset; /* test hook: reset returns broken JSON */
  int destroyed;
} c_world;

static void c_world_init(c_world* w) {
  memset(w, 0, sizeof *w);
  c_box block = {"red block", {0.10, 0.10, 0.0}, {0.14, 0.14, 0.04}, 1};
  c_box plate = {"plate", {-0.20, -0.20, 0.0}, {-0.05, -0.05, 0.01}, 0};
  w->boxes[0] = block;
  w->boxes[1] = plate;
  w->ee[0] = 0.0;
  w->ee[1] = 0.0;
  w->ee[2] = 0.3;
  w->gripper = 1.0;
  w->held = -1;
}

static int c_reset(void* ud, const char* task_json, uint64_t seed, const char** out) {
  c_world* w = (c_world*)ud;
  (void)task_json;
  (void)seed;
  if (w->fail_reset) {
    snprintf(w->error, sizeof w->error, "the simulator is not running");
    return 42;
  }
  const int malformed = w->malformed_reset; /* a test hook survives the reset */
  c_world_init(w);
  w->malformed_reset = malformed;
  if (w->malformed_reset) {
    snprintf(w->json, sizeof w->json, "{\"object_names\": [\"red block\"");
  } else {
    snprintf(w->json, sizeof w->json,
             "{\"object_names\": [\"red block\", \"plate\"], \"workspace\": {\"min\": [-0.5, -0.5, 0.0], "
             "\"max\": [0.5, 0.5, 0.6]}}");
  }
  *out = w->json;
  return 0;
}

static int c_detect(void* ud, const char* name, const char** out) {
  c_world* w = (c_world*)ud;
  for (int i = 0; i < 2; ++i) {
    const c_box* b = &w->boxes[i];
    if (strcmp(b->name, name) != 0) continue;
    /* A 3x3x3 lattice over the box stands in for perceived points. */
    int n = snprintf(w->json, sizeof w->json,
                     "{\"name\": \"%s\", \"position\": [%g, %g, %g], \"aabb\": {\"min\": [%g, %g, %g], "
                     "\"max\": [%g, %g, %g]}, \"normal\": [0, 0, 1], \"points\": [",
                     b->name, (b->min[0] + b->max[0]) / 2, (b->min[1] + b->max[1]) / 2, (b->min[2] + b->max[2]) / 2,
                     b->min[0], b->min[1], b->min[2], b->max[0], b->max[1], b->max[2]);
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c)
        for (int d = 0; d < 3; ++d)
          n += snprintf(w->json + n, sizeof w->json - (size_t)n, "%s[%g, %g, %g]", (a + c + d) ? ", " : "",
                        b->min[0] + a / 2.0 * (b->max[0] - b->min[0]), b->min[1] + c / 2.0 * (b->max[1] - b->min[1]),
                        b->min[2] + d / 2.0 * (b->max[2] - b->min[2]));
    snprintf(w->json + n, sizeof w->json - (size_t)n, "]}");
    *out = w->json;
    return 0;
  }
  snprintf(w->error, sizeof w->error, "no object named '%s'", name);
  return 3;
}

static int c_end_effector(void* ud, const char** out) {
  c_world* w = (c_world*)ud;
  snprintf(w->json, sizeof w->json,
           "{\"pose\": {\"position\": [%g, %g, %g], \"orientation\": [1, 0, 0, 0]}, \"gripper_opening\": %g, "
           "\"holding\": %s%s%s}",
           w->ee[0], w->ee[1], w->ee[2], w->gripper, w->held >= 0 ? "\"" : "",
           w->held >= 0 ? w->boxes[w->held].name : "null", w->held >= 0 ? "\"" : "");
  *out = w->json;
  return 0;
}

/* Reads the next number of the trajectory JSON and moves past it. */
static double c_number(const char** p) {
  while (**p && !(**p == '-' || (**p >= '0' && **p <= '9'))) ++*p;
  const char* start = *p;
  double v = strtod(start, NULL);
  while (**p && (**p == '-' || **p == '+' || **p == '.' || **p == 'e' || **p == 'E' || (**p >= '0' && **p <= '9'))) ++*p;
  return v;
}

static void c_drop(c_world* w, int i) {
  c_box* b = &w->boxes[i];
  double cx = (b->min[0] + b->max[0]) / 2, cy = (b->min[1] + b->max[1]) / 2, support = 0.0;
  for (int k = 0; k < 2; ++k) {
    if (k == i) continue;
    const c_box* o = &w->boxes[k];
    if (cx >= o->min[0] && cx <= o->max[0] && cy >= o->min[1] && cy <= o->max[1] && o->max[2] <= b->min[2] + 1e-9 &&
        o->max[2] > support)
      support = o->max[2];
  }
  const double h = b->max[2] - b->min[2];
  b->min[2] = support;
  b->max[2] = support + h;
}

static int c_follow(void* ud, const char* trajectory_json, int32_t step_index, const char** out) {
  c_world* w = (c_world*)ud;
  (void)step_index;
  int n = snprintf(w->json, sizeof w->json, "{\"outcomes\": [");
  int count = 0;
  const char* p = trajectory_json;
  /* Each waypoint is {"gripper": g, "pose": {"orientation": [...], "position": [x, y, z]}, ...}
     (keys in alphabetical order). */
  while ((p = strstr(p, "\"gripper\"")) != NULL) {
    double pos[3], g;
    p += 9;
    g = c_number(&p);
    p = strstr(p, "\"position\"");
    if (!p) break;
    p += 10;
    pos[0] = c_number(&p);
    pos[1] = c_number(&p);
    pos[2] = c_number(&p);
    if (w->held >= 0)
      for (int a = 0; a < 3; ++a) {
        w->boxes[w->held].min[a] += pos[a] - w->ee[a];
        w->boxes[w->held].max[a] += pos[a] - w->ee[a];
      }
    memcpy(w->ee, pos, sizeof pos);
    const int close = g < 0.5;
    if (close && w->held < 0 && w->gripper >= 0.5) {
      const c_box* b = &w->boxes[0];
      int inside = 1;
      for (int a = 0; a < 3; ++a) inside &= w->ee[a] >= b->min[a] - 0.03 && w->ee[a] <= b->max[a] + 0.03;
      if (inside) w->held = 0;
    } else if (!close && w->held >= 0) {
      const int i = w->held;
      w->held = -1;
      c_drop(w, i);
    }
    w->gripper = close ? 0.0 : 1.0;
    n += snprintf(w->json + n, sizeof w->json - (size_t)n, "%s\"reached\"", count++ ? ", " : "");
  }
  snprintf(w->json + n, sizeof w->json - (size_t)n, "], \"completed\": true}");
  *out = w->json;
  return 0;
}

static int c_success(void* ud, int* out) {
  c_world* w = (c_world*)ud;
  const c_box *b = &w->boxes[0], *p = &w->boxes[1];
  const double cx = (b->min[0] + b->max[0]) / 2, cy = (b->min[1] + b->max[1]) / 2;
  *out = w->held < 0 && cx >= p->min[0] && cx <= p->max[0] && cy >= p->min[1] && cy <= p->max[1] &&
         fabs(b->min[2] - p->max[2]) < 0.005;
  return 0;
}

static const char* c_last_error(void* ud) { return ((c_world*)ud)->error; }
static void c_destroy(void* ud) { ((c_world*)ud)->destroyed = 1; }

static vsk_environment_vtable c_world_vtable(c_world* w) {
  vsk_environment_vtable v = VSK_ENVIRONMENT_VTABLE_INIT;
  v.user_data = w;
  v.reset = c_reset;
  v.detect = c_detect;
  v.end_effector = c_end_effector;
  v.follow = c_follow;
  v.success = c_success;
  v.last_error = c_last_error;
  v.destroy = c_destroy;
  return v;
}

/* A vsk_environment_factory: a new world per call, owned by the environment
 * handle (its destroy frees it). The loop's workers each make one. */
static int c_world_factory(void* user_data, vsk_environment** out) {
  (void)user_data;
  c_world* w = (c_world*)malloc(sizeof(c_world));
  if (!w) return 12;
  c_world_init(w);
  vsk_environment_vtable v = c_world_vtable(w);
  v.destroy = free; /* the environment owns its world */
  return vsk_environment_create(out, &v);
}

#endif /* VIRESKILL_EXAMPLES_C_WORLD_H */
