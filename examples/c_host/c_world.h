/* A small tabletop world written in C against vsk_environment_vtable: a red
 * block and a plate on a table, a gripper that teleports along the waypoints
 * it is given, grasps what is within 3 cm of its fingertips when it closes,
 * and drops what it holds onto whatever is below. Success: the block rests on
 * the plate. Used by examples/c_host and the C ABI tests (tests/capi).
 *
 * Two options make it a world reflection can work in (c_world_options):
 *   camera      0: no frames; 1: RGB frames only; 2: RGB-D frames with
 *               instance masks and the camera (what the perception reflector
 *               needs): one 160 x 120 frame from a camera above the table at
 *               reset and at the end of every motion, ray-cast from the boxes.
 *   bounce_cm   a block released more than this far above what it lands on
 *               bounces off 15 cm towards the front (0: never): a physical
 *               failure the camera sees and a lower release repairs.
 * The gripper reports its *measured* opening: the block's width over the jaws'
 * 8 cm while it holds the block, 0 when closed on nothing, 1 open. */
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

#define C_FRAME_W 160
#define C_FRAME_H 120
#define C_MAX_FRAMES 48

/* The recorded video (malloc'd by c_world_video; kept across resets). */
typedef struct c_video {
  int count;
  int32_t step[C_MAX_FRAMES];
  uint8_t rgb[C_MAX_FRAMES][C_FRAME_W * C_FRAME_H * 3];
  uint16_t depth_mm[C_MAX_FRAMES][C_FRAME_W * C_FRAME_H];
  uint8_t segments[C_MAX_FRAMES][C_FRAME_W * C_FRAME_H];
} c_video;

typedef struct c_world_options {
  int camera;       /* 0 none, 1 RGB, 2 RGB-D + masks */
  double bounce_cm; /* 0: releases never bounce */
} c_world_options;

typedef struct c_world {
  c_box boxes[2]; /* 0: red block, 1: plate */
  double ee[3];
  double gripper; /* 1 open, 0 closed */
  int held;       /* index of the held box, -1 none */
  char json[8192];
  char error[256];
  int fail_reset;      /* test hook: reset fails with code 42 */
  int malformed_reset; /* test hook: reset returns broken JSON */
  int fail_follow;     /* test hook: follow fails with code 7 */
  int destroyed;
  c_world_options options;
  c_video* video;      /* NULL unless options.camera */
} c_world;

/* The camera: above the front of the table, looking down at its centre. */
static const double kCamPos[3] = {0.4, 0.0, 0.6};
static const double kCamTarget[3] = {-0.03, -0.03, 0.0};
static const double kCamFovy = 50.0;

static void c_camera_axes(double rot[9]) { /* row-major; columns: right, up, back */
  double back[3], right[3], up[3], n;
  for (int a = 0; a < 3; ++a) back[a] = kCamPos[a] - kCamTarget[a];
  n = sqrt(back[0] * back[0] + back[1] * back[1] + back[2] * back[2]);
  for (int a = 0; a < 3; ++a) back[a] /= n;
  /* right = z_world x back */
  right[0] = -back[1];
  right[1] = back[0];
  right[2] = 0.0;
  n = sqrt(right[0] * right[0] + right[1] * right[1]);
  for (int a = 0; a < 3; ++a) right[a] /= n;
  up[0] = back[1] * right[2] - back[2] * right[1];
  up[1] = back[2] * right[0] - back[0] * right[2];
  up[2] = back[0] * right[1] - back[1] * right[0];
  for (int r = 0; r < 3; ++r) {
    rot[3 * r + 0] = right[r];
    rot[3 * r + 1] = up[r];
    rot[3 * r + 2] = back[r];
  }
}

/* Ray-casts the boxes and the table plane (z = 0) into frame `f`. */
static void c_render(c_world* w, int f) {
  double rot[9];
  c_camera_axes(rot);
  const double fpx = 0.5 * C_FRAME_H / tan(0.5 * kCamFovy * 3.14159265358979 / 180.0);
  static const uint8_t colours[3][3] = {{200, 30, 30}, {235, 235, 235}, {120, 100, 80}};
  for (int r = 0; r < C_FRAME_H; ++r)
    for (int c = 0; c < C_FRAME_W; ++c) {
      const double dc[3] = {(c + 0.5 - 0.5 * C_FRAME_W) / fpx, (0.5 * C_FRAME_H - (r + 0.5)) / fpx, -1.0};
      double dir[3];
      for (int a = 0; a < 3; ++a) dir[a] = rot[3 * a] * dc[0] + rot[3 * a + 1] * dc[1] + rot[3 * a + 2] * dc[2];
      double best = 1e9;
      int owner = -1; /* -1 nothing, 0/1 a box, 2 the table */
      for (int i = 0; i < 2; ++i) {
        double t0 = 0, t1 = best;
        int hit = 1;
        for (int a = 0; a < 3 && hit; ++a) {
          const double o = kCamPos[a], v = dir[a];
          if (fabs(v) < 1e-12) {
            hit = o >= w->boxes[i].min[a] && o <= w->boxes[i].max[a];
            continue;
          }
          double ta = (w->boxes[i].min[a] - o) / v, tb = (w->boxes[i].max[a] - o) / v;
          if (ta > tb) {
            const double s = ta;
            ta = tb;
            tb = s;
          }
          if (ta > t0) t0 = ta;
          if (tb < t1) t1 = tb;
          hit = t0 <= t1;
        }
        if (hit && t0 < best) best = t0, owner = i;
      }
      if (dir[2] < 0) {
        const double t = -kCamPos[2] / dir[2];
        if (t < best) best = t, owner = 2;
      }
      const size_t px = (size_t)r * C_FRAME_W + (size_t)c;
      c_video* v = w->video;
      const uint8_t* col = owner >= 0 ? colours[owner] : colours[2];
      for (int k = 0; k < 3; ++k) v->rgb[f][3 * px + (size_t)k] = owner >= 0 ? col[k] : 0;
      /* t along dir is the depth along the optical axis (dc has z = -1). */
      v->depth_mm[f][px] = owner >= 0 ? (uint16_t)(best * 1000.0 + 0.5) : 0;
      v->segments[f][px] = (uint8_t)(owner == 0 || owner == 1 ? owner + 1 : 0);
    }
}

static void c_record(c_world* w, int32_t step) {
  if (!w->options.camera || !w->video || w->video->count >= C_MAX_FRAMES) return;
  const int f = w->video->count++;
  w->video->step[f] = step;
  c_render(w, f);
}

static void c_world_init(c_world* w) {
  const c_world_options options = w->options;
  c_video* video = w->video;
  memset(w, 0, sizeof *w);
  w->options = options;
  w->video = video;
  c_box block = {"red block", {0.10, 0.10, 0.0}, {0.14, 0.14, 0.04}, 1};
  c_box plate = {"plate", {-0.20, -0.20, 0.0}, {-0.05, -0.05, 0.01}, 0};
  w->boxes[0] = block;
  w->boxes[1] = plate;
  w->ee[0] = 0.0;
  w->ee[1] = 0.0;
  w->ee[2] = 0.3;
  w->gripper = 1.0;
  w->held = -1;
  if (w->video) w->video->count = 0;
}

/* A world with these options (c_world_free releases its video). */
static void c_world_make(c_world* w, c_world_options options) {
  memset(w, 0, sizeof *w);
  w->options = options;
  if (options.camera) w->video = (c_video*)calloc(1, sizeof(c_video));
  c_world_init(w);
}
static void c_world_free(c_world* w) {
  free(w->video);
  w->video = NULL;
}

static int c_reset(void* ud, const char* task_json, uint64_t seed, const char** out) {
  c_world* w = (c_world*)ud;
  (void)task_json;
  (void)seed;
  if (w->fail_reset) {
    snprintf(w->error, sizeof w->error, "the simulator is not running");
    return 42;
  }
  const int malformed = w->malformed_reset, fail_follow = w->fail_follow; /* test hooks survive the reset */
  c_world_init(w);
  w->malformed_reset = malformed;
  w->fail_follow = fail_follow;
  c_record(w, -1);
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
  /* The measured jaw gap: the held block's width over the 8 cm jaws. */
  const double opening =
      w->held >= 0 ? (w->boxes[w->held].max[1] - w->boxes[w->held].min[1]) / 0.08 : w->gripper;
  snprintf(w->json, sizeof w->json,
           "{\"pose\": {\"position\": [%g, %g, %g], \"orientation\": [1, 0, 0, 0]}, \"gripper_opening\": %g, "
           "\"holding\": %s%s%s}",
           w->ee[0], w->ee[1], w->ee[2], opening, w->held >= 0 ? "\"" : "",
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
  const double fall = b->min[2] - support;
  b->min[2] = support;
  b->max[2] = support + h;
  if (w->options.bounce_cm > 0 && fall > 0.01 * w->options.bounce_cm) {
    /* Dropped from too high: it bounces off towards the front onto the table. */
    b->min[0] += 0.15;
    b->max[0] += 0.15;
    b->min[2] = 0.0;
    b->max[2] = h;
  }
}

static int c_follow(void* ud, const char* trajectory_json, int32_t step_index, const char** out) {
  c_world* w = (c_world*)ud;
  if (w->fail_follow) {
    snprintf(w->error, sizeof w->error, "the arm's controller is off");
    return 7;
  }
  int n = snprintf(w->json, sizeof w->json, "{\"outcomes\": [");
  int count = 0;
  /* Each waypoint is an object {"gripper": g, "pose": {"orientation": [...],
     "position": [x, y, z]}, ...} in any key order: each one is cut out by
     its braces and its two fields looked up inside it. */
  const char* p = strstr(trajectory_json, "\"waypoints\"");
  p = p ? strchr(p, '[') : NULL;
  char waypoint[1024];
  while (p && (p = strchr(p, '{')) != NULL) {
    const char* start = p;
    int depth = 0;
    do {
      if (*p == '{') ++depth;
      else if (*p == '}') --depth;
      ++p;
    } while (*p && depth > 0);
    const size_t len = (size_t)(p - start) < sizeof waypoint - 1 ? (size_t)(p - start) : sizeof waypoint - 1;
    memcpy(waypoint, start, len);
    waypoint[len] = '\0';
    const char* gk = strstr(waypoint, "\"gripper\"");
    const char* pk = strstr(waypoint, "\"position\"");
    if (!gk || !pk) break;
    double pos[3], g;
    gk += 9;
    g = c_number(&gk);
    pk += 10;
    pos[0] = c_number(&pk);
    pos[1] = c_number(&pk);
    pos[2] = c_number(&pk);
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
  c_record(w, step_index);
  *out = w->json;
  return 0;
}

static int c_frame_count(void* ud, size_t* out) {
  c_world* w = (c_world*)ud;
  *out = w->video ? (size_t)w->video->count : 0;
  return 0;
}

static const char* const kLabels[] = {"red block", "plate"};

static int c_frame(void* ud, size_t index, vsk_frame* out) {
  c_world* w = (c_world*)ud;
  if (!w->video || index >= (size_t)w->video->count) {
    snprintf(w->error, sizeof w->error, "no frame %zu", index);
    return 4;
  }
  /* Fill the fields one by one: the library's struct may be older than this header. */
  out->width = C_FRAME_W;
  out->height = C_FRAME_H;
  out->step_index = w->video->step[index];
  out->timestamp = 0.1 * (double)index;
  out->rgb = w->video->rgb[index];
  if (w->options.camera >= 2 && out->struct_size >= sizeof(vsk_frame)) {
    out->depth_mm = w->video->depth_mm[index];
    out->segments = w->video->segments[index];
    out->labels = kLabels;
    out->label_count = 2;
    out->has_camera = 1;
    for (int a = 0; a < 3; ++a) out->camera_position[a] = kCamPos[a];
    c_camera_axes(out->camera_rotation);
    out->camera_fovy_degrees = kCamFovy;
  }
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
  if (w->options.camera) {
    v.frame_count = c_frame_count;
    v.frame = c_frame;
    v.sensors = VSK_SENSORS_DECLARED | VSK_SENSORS_FRAMES | (w->options.camera >= 2 ? VSK_SENSORS_PERCEPTION : 0u);
  }
  return v;
}

static void c_world_delete(void* ud) {
  c_world* w = (c_world*)ud;
  c_world_free(w);
  free(w);
}

/* A vsk_environment_factory: a new world per call, owned by the environment
 * handle (its destroy frees it). The loop's workers each make one.
 * `user_data`: a c_world_options (NULL: no camera, no bouncing). */
static int c_world_factory(void* user_data, vsk_environment** out) {
  c_world* w = (c_world*)malloc(sizeof(c_world));
  if (!w) return 12;
  c_world_options o = {0, 0.0};
  if (user_data) o = *(const c_world_options*)user_data;
  c_world_make(w, o);
  if (o.camera && !w->video) {
    free(w);
    return 12;
  }
  vsk_environment_vtable v = c_world_vtable(w);
  v.destroy = c_world_delete; /* the environment owns its world */
  return vsk_environment_create(out, &v);
}

#endif /* VIRESKILL_EXAMPLES_C_WORLD_H */
