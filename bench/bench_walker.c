/* bench_walker.c: the walker's speed (runtime/walker.c on the humanoid_r_ext walker table), in C.
 *
 *   bench_walker scenario|step|gains --q0 v,v,... [--qd0 v,...] [--reps N] [--max-time S]
 *                [--nsteps N] [--block N] [--gains G,G,...] [--gain-steps N] [--set NAME=VALUE]...
 *
 * scenario: drm_walker_step in a loop from (--q0, --qd0) with the default parameters until a fall
 *   or --max-time simulated seconds (default 30): simulated s per wall s (best and median of
 *   --reps runs, default 7), the cost of a control period, the steps walked. Only the stepping
 *   loop is timed.
 * step: one time step with the contacts (drm_walker_integrate, one step a call, the controller's
 *   torque at the start held) from (--q0, --qd0), in blocks of --block steps (default 250; reset
 *   between blocks, outside the timed region) until --nsteps (default 5000) per repetition; ns a
 *   step, and the state after one block (for bench_walker_mujoco.py).
 * gains: the whole C loop (init, reset, stepping) at K_z in --gains (default 1100,950,900), each
 *   until --gain-steps swaps (default 200) or a fall or 3 s a step + 5 s.
 * --set NAME=VALUE sets a double or int field of drm_walker_params (walker.h) by name.
 * Output: one JSON object (bench/bench_walker_mujoco.py reads it). */
#define _POSIX_C_SOURCE 199309L

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "humanoid_r_ext_walker.h"
#include "walker.h"

#define NVMAX DRM_WALKER_MAX_NV
#define MAX_REPS 101
#define MAX_GAINS 8

typedef struct cfg {
  drm_walker_params p;
  double q0[NVMAX], qd0[NVMAX];
  int reps;
  double max_time;
  long nsteps, block;
  double gains[MAX_GAINS];
  int ngains, gain_steps;
} cfg;

#define F(name, is_int) {#name, offsetof(drm_walker_params, name), is_int}
static const struct {
  const char *name;
  size_t off;
  int is_int;
} FIELDS[] = {F(amp_f5, 0),     F(amp_w11, 0),    F(period, 0),      F(mu, 0),         F(dt_control, 0),
              F(substeps, 1),   F(v_d, 0),        F(head_x0, 0),     F(head_z, 0),     F(head_y, 0),
              F(head_min_z, 0), F(target_mode, 1), F(target_lead, 0), F(resync_at_swap, 1), F(swap_rule, 1),
              F(limits, 1),     F(erp, 0),        F(solver_tol, 0),  F(solver_iter, 1), F(solver_reg, 0),
              F(amp_f6, 0),     F(period_f6, 0),  F(phase_f6, 0),    F(amp_f7, 0),     F(phase_f7, 0),
              F(k_ankle, 0),    F(ankle_rest, 0), F(k_trunk, 0)};
#undef F

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int popcount(unsigned m) {
  int n = 0;
  for (; m; m &= m - 1u) ++n;
  return n;
}

static int cmp_d(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median(int n, double *x) {
  qsort(x, (size_t)n, sizeof *x, cmp_d);
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

static double best(int n, const double *x) {
  double b = x[0];
  int i;
  for (i = 1; i < n; ++i) b = x[i] < b ? x[i] : b;
  return b;
}

static int parse_vec(const char *s, double *v, int nmax) {
  int n = 0;
  char *end;
  while (*s && n < nmax) {
    v[n++] = strtod(s, &end);
    if (end == s) return -1;
    s = *end == ',' ? end + 1 : end;
  }
  return n;
}

static void die(const char *msg, const char *arg) {
  fprintf(stderr, "bench_walker: %s%s\n", msg, arg ? arg : "");
  exit(2);
}

static drm_walker *make(double **buf, const drm_walker_params *p) {
  const drm_walker_model *wm = &drm_walker_model_humanoid_r_ext;
  size_t nb = drm_walker_work_size(wm);
  drm_walker *w = NULL;
  int st;
  *buf = malloc(nb * sizeof(double));
  if (!*buf) die("out of memory", NULL);
  st = drm_walker_init(*buf, nb, wm, p, &w);
  if (st != DRM_OK) die("drm_walker_init: ", drm_status_message(st));
  return w;
}

static void reset(drm_walker *w, const cfg *c) {
  int st = drm_walker_reset(w, c->q0, c->qd0, 0);
  if (st != DRM_OK) die("drm_walker_reset: ", drm_status_message(st));
}

static void scenario(const cfg *c) {
  double rate[MAX_REPS], per[MAX_REPS], t_sim = 0.0;
  double *buf;
  drm_walker *w = make(&buf, &c->p);
  drm_walker_state s;
  int r, steps = 0, fell = 0;
  long periods = 0;
  for (r = 0; r < c->reps; ++r) {
    double t0, el;
    reset(w, c);
    periods = 0;
    t0 = now();
    do {
      drm_walker_step(w);
      drm_walker_get_state(w, &s);
      ++periods;
    } while (!s.fell && s.t < c->max_time);
    el = now() - t0;
    rate[r] = s.t / el;
    per[r] = 1e6 * el / (double)periods;
    t_sim = s.t, steps = s.steps, fell = s.fell;
  }
  {
    double rb = rate[0], pb = best(c->reps, per);
    for (r = 1; r < c->reps; ++r) rb = rate[r] > rb ? rate[r] : rb;
    printf("{\"what\": \"scenario\", \"t_sim_s\": %.6g, \"steps\": %d, \"fell\": %d, \"periods\": %ld, "
           "\"realtime_best\": %.6g, \"realtime_median\": %.6g, \"period_us_best\": %.6g, "
           "\"period_us_median\": %.6g}\n",
           t_sim, steps, fell, periods, rb, median(c->reps, rate), pb, median(c->reps, per));
  }
  free(buf);
}

static void step(const cfg *c) {
  double ns[MAX_REPS], tau[NVMAX], h = c->p.dt_control / (double)c->p.substeps;
  double *buf;
  drm_walker *w = make(&buf, &c->p);
  drm_walker_state s;
  int r, i, nv = drm_walker_model_humanoid_r_ext.model->nv;
  reset(w, c);
  drm_walker_get_state(w, &s);
  memcpy(tau, s.tau, sizeof tau);
  for (r = 0; r < c->reps; ++r) {
    long done = 0;
    double el = 0.0;
    while (done < c->nsteps) {
      long n = c->block < c->nsteps - done ? c->block : c->nsteps - done, k;
      double t0;
      reset(w, c);
      t0 = now();
      for (k = 0; k < n; ++k) drm_walker_integrate(w, tau, h, 1);
      el += now() - t0;
      done += n;
    }
    ns[r] = 1e9 * el / (double)c->nsteps;
  }
  /* the state after one block, for the check against MuJoCo */
  reset(w, c);
  for (i = 0; i < c->block; ++i) drm_walker_integrate(w, tau, h, 1);
  drm_walker_get_state(w, &s);
  printf("{\"what\": \"step\", \"h\": %.17g, \"block\": %ld, \"ns_best\": %.6g, \"ns_median\": %.6g, "
         "\"contacts_loaded\": %d, \"tau\": [",
         h, c->block, best(c->reps, ns), median(c->reps, ns), popcount(s.load_mask));
  for (i = 0; i < nv; ++i) printf("%s%.17g", i ? ", " : "", tau[i]);
  printf("], \"q\": [");
  for (i = 0; i < nv; ++i) printf("%s%.17g", i ? ", " : "", s.q[i]);
  printf("], \"qd\": [");
  for (i = 0; i < nv; ++i) printf("%s%.17g", i ? ", " : "", s.qd[i]);
  printf("]}\n");
  free(buf);
}

static void gains(const cfg *c) {
  double wall[MAX_REPS], t_sim = 0.0;
  int r, g, steps[MAX_GAINS] = {0};
  for (r = 0; r < c->reps; ++r) {
    double t0 = now();
    t_sim = 0.0;
    for (g = 0; g < c->ngains; ++g) {
      drm_walker_params p = c->p;
      double *buf;
      drm_walker *w;
      drm_walker_state s;
      double tmax = 3.0 * c->gain_steps + 5.0;
      p.kp[2] = c->gains[g];
      w = make(&buf, &p);
      reset(w, c);
      do {
        drm_walker_step(w);
        drm_walker_get_state(w, &s);
      } while (!s.fell && s.steps < c->gain_steps && s.t < tmax);
      steps[g] = s.steps;
      t_sim += s.t;
      free(buf);
    }
    wall[r] = now() - t0;
  }
  printf("{\"what\": \"gains\", \"wall_s_best\": %.6g, \"wall_s_median\": %.6g, \"t_sim_s\": %.6g, \"steps\": [",
         best(c->reps, wall), median(c->reps, wall), t_sim);
  for (g = 0; g < c->ngains; ++g) printf("%s%d", g ? ", " : "", steps[g]);
  printf("]}\n");
}

int main(int argc, char **argv) {
  cfg c;
  const char *what;
  int i, have_q0 = 0;
  memset(&c, 0, sizeof c);
  drm_walker_default_params(&drm_walker_model_humanoid_r_ext, &c.p);
  c.reps = 7, c.max_time = 30.0, c.nsteps = 5000, c.block = 250, c.gain_steps = 200;
  c.gains[0] = 1100, c.gains[1] = 950, c.gains[2] = 900, c.ngains = 3;
  if (argc < 2) die("usage: bench_walker scenario|step|gains --q0 ... (see the file's comment)", NULL);
  what = argv[1];
  for (i = 2; i < argc; ++i) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!v) die("missing value after ", a);
    if (!strcmp(a, "--q0")) {
      if (parse_vec(v, c.q0, NVMAX) != drm_walker_model_humanoid_r_ext.model->nv) die("--q0: need nv numbers: ", v);
      have_q0 = 1;
    } else if (!strcmp(a, "--qd0")) {
      if (parse_vec(v, c.qd0, NVMAX) != drm_walker_model_humanoid_r_ext.model->nv) die("--qd0: need nv numbers: ", v);
    } else if (!strcmp(a, "--reps")) {
      c.reps = atoi(v);
      if (c.reps < 1 || c.reps > MAX_REPS) die("--reps: 1..101, got ", v);
    } else if (!strcmp(a, "--max-time")) {
      c.max_time = atof(v);
    } else if (!strcmp(a, "--nsteps")) {
      c.nsteps = atol(v);
    } else if (!strcmp(a, "--block")) {
      c.block = atol(v);
    } else if (!strcmp(a, "--gain-steps")) {
      c.gain_steps = atoi(v);
    } else if (!strcmp(a, "--gains")) {
      c.ngains = parse_vec(v, c.gains, MAX_GAINS);
      if (c.ngains < 1) die("--gains: ", v);
    } else if (!strcmp(a, "--set")) {
      const char *eq = strchr(v, '=');
      size_t k, n = eq ? (size_t)(eq - v) : 0;
      int found = 0;
      for (k = 0; eq && k < sizeof FIELDS / sizeof FIELDS[0]; ++k)
        if (strlen(FIELDS[k].name) == n && !strncmp(FIELDS[k].name, v, n)) {
          char *base = (char *)&c.p + FIELDS[k].off;
          if (FIELDS[k].is_int)
            *(int *)(void *)base = atoi(eq + 1);
          else
            *(double *)(void *)base = atof(eq + 1);
          found = 1;
        }
      if (!found) die("--set: unknown field in ", v);
    } else {
      die("unknown option ", a);
    }
    ++i;
  }
  if (!have_q0) die("--q0 is required (bench_walker_mujoco.py passes bindings.walk's start)", NULL);
  if (!strcmp(what, "scenario")) {
    scenario(&c);
  } else if (!strcmp(what, "step")) {
    step(&c);
  } else if (!strcmp(what, "gains")) {
    gains(&c);
  } else {
    die("unknown measurement ", what);
  }
  return 0;
}
