/* bench_walker.c: the walker's speed (runtime/walker.c on humanoid_r_ext), in C.
 *
 *   bench_walker [all|scenario|step|gains] [--json] [--reps N] [scenario options] [step options]
 *
 * scenario: drm_walker_step in a loop from the start posture of bindings/walk.py's initial_posture()
 *   until a fall or --max-time simulated seconds (default 30); prints simulated s per wall s (best
 *   and median of --reps runs, default 7), control periods per wall s, the simulated time covered,
 *   the events and the fall, if any. Only the stepping loop is timed, not init or reset.
 * step: one fixed-torque integration step of the FLAT state (17 free coordinates, the supporting
 *   foot locked), drm_walker_integrate_fixed from the start posture, in blocks of --block steps
 *   (default 250; the walker is reset between blocks, outside the timed region) until --nsteps
 *   steps (default 2000) per repetition. Variants: semi-implicit Euler at 3 ms, one step per call
 *   (the call's refresh included) and --block steps per call (refresh amortised), Euler at 2 ms,
 *   and RK4 at 75 us (3 ms / 40), --block steps per call. The torque is the controller's at the
 *   start, held. Repetitions are interleaved, the order reversed on odd ones. The state after one
 *   block of each integrator is printed too, so that bench_walker_mujoco.py can check MuJoCo's
 *   trajectory against it.
 * gains: the three-gain study: wall time of the whole C loop (init, head target, reset, stepping)
 *   for K_p z = 1100, 950, 900 (--gains), each until --gain-steps support swaps (default 200), a
 *   fall, or --gain-max-time simulated seconds (default 3 x steps + 5 s, as bindings/walk.py's run);
 *   the best and median of --reps runs of the whole study.
 *
 * Start state and parameters: --crouch A --hip-f H --knee-f K (initial_posture's, defaults 0.15,
 * -0.3, 0.5), or --q0 with all 21 coordinates comma-separated (--qd0 likewise, default 0); --mode M
 * (default 0, FLAT), --side S (default 0); --kp KX,KY,KZ (default 20,290,1100); --set NAME=VALUE for
 * any other field of drm_walker_params (e.g. --set integrator=0 --set substeps=40). head_x0 defaults
 * to the head's start x (the true world), as in bindings/walk.py's run.
 *
 * --json prints one JSON object instead of the tables (bench/bench_walker_mujoco.py reads it). */
#define _POSIX_C_SOURCE 199309L

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "drm.h"
#include "humanoid_r_ext_model.h"
#include "walker.h"

/* the flags bench.mk compiles the runtime with, for the report */
#ifndef BENCH_WALKER_CFLAGS_STR
#define BENCH_WALKER_CFLAGS_STR "unknown"
#endif

#define NV DRM_WALKER_NV
#define NEV_KINDS 16
#define MAX_GAINS 16
#define MAX_REPS 1001

static const char *const ev_names[NEV_KINDS] = {"?",      "toe_off",  "heel_down", "slip",     "stick",
                                                "heel_strike", "swap", "heel_lift", "liftoff", "collapse",
                                                "failure", "ds_unload", "?", "?", "?", "?"};

/* ---- options --------------------------------------------------------------------------------- */

typedef struct cfg {
  drm_walker_params p;
  int head_x0_set;
  double q0[NV], qd0[NV];
  int mode, side;
  int reps;
  double max_time;   /* scenario */
  long nsteps;       /* step: steps per repetition */
  long block;        /* step: steps between resets */
  double gains[MAX_GAINS];
  int ngains;
  int gain_steps;
  double gain_max_time; /* <= 0: 3 x gain_steps + 5 */
  int json;
} cfg;

/* the fields of drm_walker_params (walker.h) besides kp, for --set and the JSON report; a field
 * missing here keeps drm_walker_default_params' value */
typedef struct param_field {
  const char *name;
  size_t off;
  int is_int;
} param_field;

static const param_field param_fields[] = {
    {"amp_f5", offsetof(drm_walker_params, amp_f5), 0},
    {"amp_w11", offsetof(drm_walker_params, amp_w11), 0},
    {"period", offsetof(drm_walker_params, period), 0},
    {"mu", offsetof(drm_walker_params, mu), 0},
    {"dt_control", offsetof(drm_walker_params, dt_control), 0},
    {"substeps", offsetof(drm_walker_params, substeps), 1},
    {"integrator", offsetof(drm_walker_params, integrator), 1},
    {"v_d", offsetof(drm_walker_params, v_d), 0},
    {"head_x0", offsetof(drm_walker_params, head_x0), 0},
    {"head_z", offsetof(drm_walker_params, head_z), 0},
    {"head_y", offsetof(drm_walker_params, head_y), 0},
    {"head_min_z", offsetof(drm_walker_params, head_min_z), 0},
    {"baumgarte", offsetof(drm_walker_params, baumgarte), 0},
    {"t_event_tol", offsetof(drm_walker_params, t_event_tol), 0},
    {"strike_ahead", offsetof(drm_walker_params, strike_ahead), 0},
    {"k_toe", offsetof(drm_walker_params, k_toe), 0},
    {"toe_min", offsetof(drm_walker_params, toe_min), 0},
    {"target_mode", offsetof(drm_walker_params, target_mode), 1},
    {"target_lead", offsetof(drm_walker_params, target_lead), 0},
    {"resync_at_swap", offsetof(drm_walker_params, resync_at_swap), 1},
};
#define N_PARAM_FIELDS (sizeof param_fields / sizeof param_fields[0])

/* comma-separated doubles into v (at most n); the count, or -1 on a malformed list */
static int parse_list(const char *s, double *v, int n) {
  int k = 0;
  while (*s) {
    char *end;
    if (k >= n) return -1;
    v[k++] = strtod(s, &end);
    if (end == s || (*end != ',' && *end != '\0')) return -1;
    s = *end == ',' ? end + 1 : end;
  }
  return k;
}

static int parse_double(const char *s, double *x) {
  char *end;
  *x = strtod(s, &end);
  return end != s && *end == '\0' && isfinite(*x);
}

static int set_param(drm_walker_params *p, const char *kv, int *head_x0_set) {
  const char *eq = strchr(kv, '=');
  size_t i, len;
  double x;
  if (!eq) return 0;
  len = (size_t)(eq - kv);
  if (!parse_double(eq + 1, &x)) return 0;
  for (i = 0; i < N_PARAM_FIELDS; ++i) {
    if (strlen(param_fields[i].name) != len || strncmp(param_fields[i].name, kv, len) != 0) continue;
    if (param_fields[i].is_int)
      *(int *)((char *)p + param_fields[i].off) = (int)x;
    else
      *(double *)((char *)p + param_fields[i].off) = x;
    if (strcmp(param_fields[i].name, "head_x0") == 0) *head_x0_set = 1;
    return 1;
  }
  return 0;
}

/* bindings/walk.py's initial_posture(crouch, hip_f, knee_f): q2 = -a, q3 = 2a, q4 = a, q5, q6 */
static void initial_posture(double crouch, double hip_f, double knee_f, double *q) {
  int i;
  for (i = 0; i < NV; ++i) q[i] = 0.0;
  q[2 + 2] = -crouch;
  q[2 + 3] = 2.0 * crouch;
  q[2 + 4] = crouch;
  q[2 + 5] = hip_f;
  q[2 + 6] = knee_f;
}

static void usage(FILE *f) {
  fprintf(f,
          "usage: bench_walker [all|scenario|step|gains] [--json] [--reps N] [--max-time S]\n"
          "         [--crouch A] [--hip-f H] [--knee-f K] [--q0 v,..(21)] [--qd0 v,..(21)] [--mode M] [--side S]\n"
          "         [--kp KX,KY,KZ] [--set NAME=VALUE]... [--nsteps N] [--block N]\n"
          "         [--gains G1,G2,..] [--gain-steps N] [--gain-max-time S]\n");
}

/* ---- timing ------------------------------------------------------------------------------------ */

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static volatile double bench_sink; /* every timed loop stores a value derived from its state here */

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median(const double *x, int n) {
  double *s = (double *)malloc(sizeof(double) * (size_t)n), m;
  if (!s || n < 1) {
    free(s);
    return NAN;
  }
  memcpy(s, x, sizeof(double) * (size_t)n);
  qsort(s, (size_t)n, sizeof(double), cmp_double);
  m = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
  free(s);
  return m;
}

static double vmin(const double *x, int n) {
  double m = x[0];
  int i;
  for (i = 1; i < n; ++i)
    if (x[i] < m) m = x[i];
  return m;
}

static double vmax(const double *x, int n) {
  double m = x[0];
  int i;
  for (i = 1; i < n; ++i)
    if (x[i] > m) m = x[i];
  return m;
}

/* ---- the walker ---------------------------------------------------------------------------------- */

typedef struct walker_buf {
  void *buf;
  drm_walker *w;
} walker_buf;

static int fail(const char *what, int st) {
  fprintf(stderr, "bench_walker: %s: %s (%d)\n", what, drm_status_message(st), st);
  return 1;
}

/* a walker on humanoid_r_ext with params p; when head_x0 is not given, the target starts at the
 * head's x in the start state (true world), as bindings/walk.py's run does */
static int make_walker(walker_buf *wb, const cfg *c, drm_walker_params p) {
  const drm_model *m = drm_model_humanoid_r_ext_get();
  size_t n = drm_walker_size(m);
  int st;
  if (n == 0) return fail("drm_walker_size", DRM_ERR_DIM);
  if (!wb->buf && !(wb->buf = malloc(n))) return fail("malloc", DRM_ERR_WORKSPACE);
  if ((st = drm_walker_init(wb->buf, n, m, &p, &wb->w)) != DRM_OK) return fail("drm_walker_init", st);
  if (!c->head_x0_set) {
    double P[3 * 32];
    int head = drm_find_point(m, "head");
    if (head < 0 || m->npoints > 32) return fail("head point", DRM_ERR_NOT_FOUND);
    if ((st = drm_walker_reset(wb->w, c->q0, c->qd0, c->mode, c->side)) != DRM_OK) return fail("drm_walker_reset", st);
    if ((st = drm_walker_points(wb->w, P)) != DRM_OK) return fail("drm_walker_points", st);
    p.head_x0 = P[3 * head];
    if ((st = drm_walker_init(wb->buf, n, m, &p, &wb->w)) != DRM_OK) return fail("drm_walker_init", st);
  }
  return 0;
}

/* ---- scenario ------------------------------------------------------------------------------------ */

typedef struct walk_result {
  double wall, sim_t;
  long periods;
  int swaps, fell, fall_reason, fall_mode;
  double fall_t;
  long events, ev_count[NEV_KINDS];
  int status; /* DRM_OK, or the first failing call's status */
} walk_result;

/* drm_walker_step until a fall, max_swaps support swaps (0: no limit) or max_time simulated s;
 * only the stepping loop is timed */
static void walk(drm_walker *w, const cfg *c, double max_time, int max_swaps, walk_result *r) {
  drm_walker_state s;
  long k, nper;
  double t0;
  memset(r, 0, sizeof *r);
  if ((r->status = drm_walker_reset(w, c->q0, c->qd0, c->mode, c->side)) != DRM_OK) return;
  nper = (long)ceil(max_time / c->p.dt_control - 1e-9);
  t0 = now_s();
  for (k = 0; k < nper; ++k) {
    int i;
    if ((r->status = drm_walker_step(w)) != DRM_OK) break;
    drm_walker_get_state(w, &s);
    r->events += s.n_ev;
    for (i = 0; i < s.n_ev && i < DRM_WALKER_MAX_EVENTS; ++i)
      r->ev_count[s.ev_kind[i] >= 0 && s.ev_kind[i] < NEV_KINDS ? s.ev_kind[i] : 0]++;
    if (s.fell || (max_swaps > 0 && s.steps >= max_swaps)) {
      ++k;
      break;
    }
  }
  r->wall = now_s() - t0;
  drm_walker_get_state(w, &s);
  bench_sink = s.q[5];
  r->periods = k;
  r->sim_t = s.t;
  r->swaps = s.steps;
  r->fell = s.fell;
  r->fall_reason = s.fall_reason;
  r->fall_mode = s.fall_mode;
  r->fall_t = s.fall_t;
}

static void print_events_json(const walk_result *r) {
  int i, first = 1;
  printf("{");
  for (i = 0; i < NEV_KINDS; ++i)
    if (r->ev_count[i]) {
      printf("%s\"%s\": %ld", first ? "" : ", ", ev_names[i], r->ev_count[i]);
      first = 0;
    }
  printf("}");
}

static void print_events_text(const walk_result *r) {
  int i;
  for (i = 0; i < NEV_KINDS; ++i)
    if (r->ev_count[i]) printf(" %s %ld", ev_names[i], r->ev_count[i]);
}

static const char *mode_name(int mode) {
  static const char *const names[4] = {"FLAT", "TOE", "SLIP_FLAT", "SLIP_TOE"};
  return mode >= 0 && mode < 4 ? names[mode] : "?";
}

static void print_vec_json(const char *key, const double *v, int n, int comma) {
  int i;
  printf("\"%s\": [", key);
  for (i = 0; i < n; ++i) printf("%s%.17g", i ? ", " : "", v[i]);
  printf("]%s", comma ? ", " : "");
}

static int run_scenario(const cfg *c, int last) {
  walker_buf wb = {NULL, NULL};
  walk_result r0, r;
  double rate[MAX_REPS], per_s[MAX_REPS];
  int i, differ = 0;
  if (make_walker(&wb, c, c->p)) return 1;
  walk(wb.w, c, c->max_time, 0, &r0); /* warm-up, and the reference run */
  if (r0.status != DRM_OK) return fail("drm_walker_step", r0.status);
  for (i = 0; i < c->reps; ++i) {
    walk(wb.w, c, c->max_time, 0, &r);
    if (r.status != DRM_OK) return fail("drm_walker_step", r.status);
    if (r.sim_t != r0.sim_t || r.periods != r0.periods || r.events != r0.events) differ = 1;
    rate[i] = r.sim_t / r.wall;
    per_s[i] = (double)r.periods / r.wall;
  }
  if (c->json) {
    printf("\"scenario\": {\"max_time_s\": %.17g, \"sim_time_s\": %.17g, \"periods\": %ld, \"swaps\": %d, "
           "\"fell\": %d, \"fall_t\": %.17g, \"fall_reason\": \"%s\", \"fall_mode\": \"%s\", \"events\": %ld, "
           "\"event_counts\": ",
           c->max_time, r0.sim_t, r0.periods, r0.swaps, r0.fell, r0.fall_t,
           r0.fell ? ev_names[r0.fall_reason >= 0 && r0.fall_reason < NEV_KINDS ? r0.fall_reason : 0] : "",
           r0.fell ? mode_name(r0.fall_mode) : "", r0.events);
    print_events_json(&r0);
    printf(", \"reps\": %d, \"deterministic\": %s, ", c->reps, differ ? "false" : "true");
    print_vec_json("sim_per_wall", rate, c->reps, 1);
    print_vec_json("periods_per_wall_s", per_s, c->reps, 1);
    printf("\"sim_per_wall_best\": %.17g, \"sim_per_wall_median\": %.17g, \"periods_per_wall_s_median\": %.17g, "
           "\"wall_per_period_us_median\": %.17g}%s\n",
           vmax(rate, c->reps), median(rate, c->reps), median(per_s, c->reps), 1e6 / median(per_s, c->reps),
           last ? "" : ",");
  } else {
    printf("scenario: drm_walker_step from the start posture, kp = (%g, %g, %g), %s, %d substep(s) of %g ms, "
           "until a fall or %g s\n",
           c->p.kp[0], c->p.kp[1], c->p.kp[2], c->p.integrator == DRM_WALKER_EULER ? "semi-implicit Euler" : "RK4",
           c->p.substeps, 1e3 * c->p.dt_control / c->p.substeps, c->max_time);
    printf("  simulated time covered   %.4f s in %ld control periods, %d support swaps\n", r0.sim_t, r0.periods,
           r0.swaps);
    if (r0.fell)
      printf("  fall                     at t = %.4f s in %s (%s)\n", r0.fall_t, mode_name(r0.fall_mode),
             ev_names[r0.fall_reason >= 0 && r0.fall_reason < NEV_KINDS ? r0.fall_reason : 0]);
    else
      printf("  fall                     none\n");
    printf("  events                   %ld%s", r0.events, r0.events ? ":" : "");
    print_events_text(&r0);
    printf("\n");
    printf("  simulated s / wall s     best %.0f, median %.0f (min %.0f) over %d runs%s\n", vmax(rate, c->reps),
           median(rate, c->reps), vmin(rate, c->reps), c->reps, differ ? " (runs differed!)" : "");
    printf("  control periods / wall s median %.0f (%.2f us a period)\n\n", median(per_s, c->reps),
           1e6 / median(per_s, c->reps));
  }
  free(wb.buf);
  return 0;
}

/* ---- one dynamics step ------------------------------------------------------------------------ */

typedef struct fixed_variant {
  const char *name, *what;
  int rk4;      /* 0: the Euler walker, 1: the RK4 one */
  double h;     /* step [s] */
  int per_call; /* 1: one integrate_fixed call per step, else one call per block */
} fixed_variant;

static const fixed_variant variants[] = {
    {"euler_3ms_call", "Euler 3 ms, integrate_fixed(w, tau, 3e-3, 1) per step", 0, 3e-3, 1},
    {"euler_3ms", "Euler 3 ms, integrate_fixed(w, tau, n*3e-3, n) / n", 0, 3e-3, 0},
    {"euler_2ms", "Euler 2 ms, integrate_fixed(w, tau, n*2e-3, n) / n", 0, 2e-3, 0},
    {"rk4_75us", "RK4 75 us, integrate_fixed(w, tau, n*75e-6, n) / n", 1, 7.5e-5, 0},
};
#define N_VARIANTS (int)(sizeof variants / sizeof variants[0])

/* ns per step of variant v: nsteps steps in blocks, from the start state, reset between blocks */
static int time_fixed(drm_walker *w, const cfg *c, const double *tau, const fixed_variant *v, double *ns) {
  long done = 0;
  double el = 0.0;
  drm_walker_state s;
  while (done < c->nsteps) {
    long n = c->nsteps - done < c->block ? c->nsteps - done : c->block, i;
    double t0;
    int st;
    if ((st = drm_walker_reset(w, c->q0, c->qd0, DRM_WALKER_FLAT, 0)) != DRM_OK) return fail("drm_walker_reset", st);
    t0 = now_s();
    if (v->per_call) {
      for (i = 0; i < n; ++i)
        if ((st = drm_walker_integrate_fixed(w, tau, v->h, 1)) != DRM_OK) break;
    } else {
      st = drm_walker_integrate_fixed(w, tau, (double)n * v->h, (int)n);
    }
    el += now_s() - t0;
    if (st != DRM_OK) return fail(v->name, st);
    drm_walker_get_state(w, &s);
    bench_sink = s.q[5];
    done += n;
  }
  *ns = 1e9 * el / (double)c->nsteps;
  return 0;
}

static int run_step(const cfg *c, int last) {
  walker_buf wb[2] = {{NULL, NULL}, {NULL, NULL}};
  drm_walker_params p = c->p;
  drm_walker_state s;
  double tau[NV], ns[N_VARIANTS][MAX_REPS];
  const drm_model *m = drm_model_humanoid_r_ext_get();
  int r, k, st;
  p.integrator = DRM_WALKER_EULER;
  if (make_walker(&wb[0], c, p)) return 1;
  p.integrator = DRM_WALKER_RK4;
  if (make_walker(&wb[1], c, p)) return 1;
  /* the controller's torque at the start, held */
  if ((st = drm_walker_reset(wb[0].w, c->q0, c->qd0, DRM_WALKER_FLAT, 0)) != DRM_OK) return fail("drm_walker_reset", st);
  drm_walker_get_state(wb[0].w, &s);
  memcpy(tau, s.tau, sizeof tau);
  for (k = 0; k < N_VARIANTS; ++k) /* warm-up */
    if (time_fixed(wb[variants[k].rk4].w, c, tau, &variants[k], &ns[k][0])) return 1;
  for (r = 0; r < c->reps; ++r)
    for (k = 0; k < N_VARIANTS; ++k) {
      int kk = r % 2 ? N_VARIANTS - 1 - k : k;
      if (time_fixed(wb[variants[kk].rk4].w, c, tau, &variants[kk], &ns[kk][r])) return 1;
    }
  if (c->json) {
    printf("\"step\": {\"nsteps\": %ld, \"block\": %ld, \"reps\": %d, ", c->nsteps, c->block, c->reps);
    print_vec_json("tau", tau, NV, 1);
    print_vec_json("q0", c->q0, NV, 1);
    print_vec_json("qd0", c->qd0, NV, 1);
    print_vec_json("damping", m->damping, NV, 1);
    printf("\"variants\": {");
    for (k = 0; k < N_VARIANTS; ++k) {
      printf("%s\"%s\": {\"what\": \"%s\", \"h\": %.17g, \"integrator\": \"%s\", \"median_ns\": %.17g, "
             "\"min_ns\": %.17g, ",
             k ? ", " : "", variants[k].name, variants[k].what, variants[k].h, variants[k].rk4 ? "rk4" : "euler",
             median(ns[k], c->reps), vmin(ns[k], c->reps));
      print_vec_json("ns", ns[k], c->reps, 0);
      printf("}");
    }
    printf("}, \"check\": [");
    /* the state after one block of each integrator, for the trajectory check against MuJoCo */
    for (k = 1; k < N_VARIANTS; ++k) {
      drm_walker *w = wb[variants[k].rk4].w;
      if ((st = drm_walker_reset(w, c->q0, c->qd0, DRM_WALKER_FLAT, 0)) != DRM_OK) return fail("drm_walker_reset", st);
      if ((st = drm_walker_integrate_fixed(w, tau, (double)c->block * variants[k].h, (int)c->block)) != DRM_OK)
        return fail(variants[k].name, st);
      drm_walker_get_state(w, &s);
      printf("%s{\"variant\": \"%s\", \"h\": %.17g, \"nsteps\": %ld, ", k > 1 ? ", " : "", variants[k].name,
             variants[k].h, c->block);
      print_vec_json("q", s.q, NV, 1);
      print_vec_json("qd", s.qd, NV, 0);
      printf("}");
    }
    printf("]}%s\n", last ? "" : ",");
  } else {
    printf("step: one fixed-torque step of the FLAT state (17 free coordinates), %ld steps a repetition in blocks "
           "of %ld from the start posture; ns per step over %d interleaved repetitions\n",
           c->nsteps, c->block, c->reps);
    printf("  %-58s %10s %10s\n", "", "median", "min");
    for (k = 0; k < N_VARIANTS; ++k)
      printf("  %-58s %10.0f %10.0f\n", variants[k].what, median(ns[k], c->reps), vmin(ns[k], c->reps));
    printf("  (RK4 at 75 us: %.1f us per 3 ms control period)\n\n", 40e-3 * median(ns[N_VARIANTS - 1], c->reps));
  }
  free(wb[0].buf);
  free(wb[1].buf);
  return 0;
}

/* ---- the three-gain study ------------------------------------------------------------------------ */

static int run_gains(const cfg *c, int last) {
  double total[MAX_REPS], max_time = c->gain_max_time > 0.0 ? c->gain_max_time : 3.0 * c->gain_steps + 5.0;
  walk_result res[MAX_GAINS];
  walker_buf wb = {NULL, NULL};
  int r, g;
  for (r = -1; r < c->reps; ++r) { /* r = -1: warm-up */
    double t0 = now_s();
    for (g = 0; g < c->ngains; ++g) {
      drm_walker_params p = c->p;
      p.kp[2] = c->gains[g];
      if (make_walker(&wb, c, p)) return 1;
      walk(wb.w, c, max_time, c->gain_steps, &res[g]);
      if (res[g].status != DRM_OK) return fail("drm_walker_step", res[g].status);
    }
    if (r >= 0) total[r] = now_s() - t0;
  }
  if (c->json) {
    printf("\"gains\": {\"gain_steps\": %d, \"max_time_s\": %.17g, \"reps\": %d, ", c->gain_steps, max_time, c->reps);
    print_vec_json("total_wall_s", total, c->reps, 1);
    printf("\"total_wall_s_min\": %.17g, \"total_wall_s_median\": %.17g, \"runs\": [", vmin(total, c->reps),
           median(total, c->reps));
    for (g = 0; g < c->ngains; ++g) {
      printf("%s{\"kp_z\": %.17g, \"sim_time_s\": %.17g, \"periods\": %ld, \"swaps\": %d, \"fell\": %d, "
             "\"fall_t\": %.17g, \"fall_reason\": \"%s\", \"events\": %ld, \"wall_s_last\": %.17g}",
             g ? ", " : "", c->gains[g], res[g].sim_t, res[g].periods, res[g].swaps, res[g].fell, res[g].fall_t,
             res[g].fell ? ev_names[res[g].fall_reason >= 0 && res[g].fall_reason < NEV_KINDS ? res[g].fall_reason : 0]
                         : "",
             res[g].events, res[g].wall);
    }
    printf("]}%s\n", last ? "" : ",");
  } else {
    printf("gains: the three-gain study, each gain until %d swaps, a fall or %g s; whole C loop (init, reset, "
           "stepping)\n",
           c->gain_steps, max_time);
    printf("  %-8s %12s %8s %8s %s\n", "kp_z", "simulated s", "periods", "swaps", "fall");
    for (g = 0; g < c->ngains; ++g) {
      printf("  %-8g %12.4f %8ld %8d ", c->gains[g], res[g].sim_t, res[g].periods, res[g].swaps);
      if (res[g].fell)
        printf("t = %.4f s (%s)\n", res[g].fall_t,
               ev_names[res[g].fall_reason >= 0 && res[g].fall_reason < NEV_KINDS ? res[g].fall_reason : 0]);
      else
        printf("none\n");
    }
    printf("  total wall time          min %.4f s, median %.4f s over %d runs\n\n", vmin(total, c->reps),
           median(total, c->reps), c->reps);
  }
  free(wb.buf);
  return 0;
}

/* ---- main ---------------------------------------------------------------------------------------- */

int main(int argc, char **argv) {
  cfg c;
  const char *what = "all";
  double crouch = 0.15, hip_f = -0.3, knee_f = 0.5;
  int i, have_q0 = 0, rc = 0;
  memset(&c, 0, sizeof c);
  drm_walker_default_params(&c.p);
  c.reps = 7;
  c.max_time = 30.0;
  c.nsteps = 2000;
  c.block = 250;
  c.gains[0] = 1100.0;
  c.gains[1] = 950.0;
  c.gains[2] = 900.0;
  c.ngains = 3;
  c.gain_steps = 200;
  for (i = 1; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    double x;
    int ok = 1;
    if (i == 1 && a[0] != '-') {
      what = a;
      continue;
    }
    if (strcmp(a, "--json") == 0) {
      c.json = 1;
      continue;
    }
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      usage(stdout);
      return 0;
    }
    if (!v) {
      usage(stderr);
      return 2;
    }
    ++i;
    if (strcmp(a, "--reps") == 0)
      ok = parse_double(v, &x) && x >= 1 && x <= MAX_REPS, c.reps = (int)x;
    else if (strcmp(a, "--max-time") == 0)
      ok = parse_double(v, &c.max_time) && c.max_time > 0.0;
    else if (strcmp(a, "--nsteps") == 0)
      ok = parse_double(v, &x) && x >= 1 && x <= 1e9, c.nsteps = (long)x;
    else if (strcmp(a, "--block") == 0)
      ok = parse_double(v, &x) && x >= 1 && x <= 1e6, c.block = (long)x;
    else if (strcmp(a, "--crouch") == 0)
      ok = parse_double(v, &crouch);
    else if (strcmp(a, "--hip-f") == 0)
      ok = parse_double(v, &hip_f);
    else if (strcmp(a, "--knee-f") == 0)
      ok = parse_double(v, &knee_f);
    else if (strcmp(a, "--q0") == 0)
      ok = parse_list(v, c.q0, NV) == NV, have_q0 = 1;
    else if (strcmp(a, "--qd0") == 0)
      ok = parse_list(v, c.qd0, NV) == NV;
    else if (strcmp(a, "--mode") == 0)
      ok = parse_double(v, &x) && x >= 0 && x <= 3, c.mode = (int)x;
    else if (strcmp(a, "--side") == 0)
      ok = parse_double(v, &x) && (x == 0 || x == 1), c.side = (int)x;
    else if (strcmp(a, "--kp") == 0)
      ok = parse_list(v, c.p.kp, 3) == 3;
    else if (strcmp(a, "--set") == 0)
      ok = set_param(&c.p, v, &c.head_x0_set);
    else if (strcmp(a, "--gains") == 0)
      ok = (c.ngains = parse_list(v, c.gains, MAX_GAINS)) > 0;
    else if (strcmp(a, "--gain-steps") == 0)
      ok = parse_double(v, &x) && x >= 1, c.gain_steps = (int)x;
    else if (strcmp(a, "--gain-max-time") == 0)
      ok = parse_double(v, &c.gain_max_time);
    else
      ok = 0;
    if (!ok) {
      fprintf(stderr, "bench_walker: bad option %s %s\n", a, v);
      usage(stderr);
      return 2;
    }
  }
  if (!have_q0) initial_posture(crouch, hip_f, knee_f, c.q0);
  if (strcmp(what, "all") && strcmp(what, "scenario") && strcmp(what, "step") && strcmp(what, "gains")) {
    usage(stderr);
    return 2;
  }
  if (c.json) {
    printf("{\"model\": \"humanoid_r_ext\", \"cflags\": \"%s\", \"params\": {\"kp\": [%.17g, %.17g, %.17g]", BENCH_WALKER_CFLAGS_STR, c.p.kp[0], c.p.kp[1],
           c.p.kp[2]);
    for (i = 0; i < (int)N_PARAM_FIELDS; ++i) {
      const char *base = (const char *)&c.p + param_fields[i].off;
      if (param_fields[i].is_int)
        printf(", \"%s\": %d", param_fields[i].name, *(const int *)base);
      else
        printf(", \"%s\": %.17g", param_fields[i].name, *(const double *)base);
    }
    printf(", \"head_x0_from_start\": %s}, \"mode\": %d, \"side\": %d, ", c.head_x0_set ? "false" : "true", c.mode,
           c.side);
    print_vec_json("q0", c.q0, NV, 1);
    print_vec_json("qd0", c.qd0, NV, 1);
    printf("\n");
  }
  if (!c.json) printf("bench_walker: runtime/walker.c on humanoid_r_ext, compiled with %s\n\n", BENCH_WALKER_CFLAGS_STR);
  if (!strcmp(what, "all") || !strcmp(what, "scenario")) rc = rc || run_scenario(&c, !strcmp(what, "scenario"));
  if (!rc && (!strcmp(what, "all") || !strcmp(what, "step"))) rc = run_step(&c, !strcmp(what, "step"));
  if (!rc && (!strcmp(what, "all") || !strcmp(what, "gains"))) rc = run_gains(&c, 1);
  if (c.json) printf("}\n");
  return rc;
}
