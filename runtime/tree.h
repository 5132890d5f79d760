/* tree.h: the rigid-body tree as a constant table, and CRBA (M), RNEA (h, g), the Jacobians and
 * the kinematic quantities as loops over it: code whose size does not grow with nv.
 *
 * The straight-line kernels of drm_model.h are CasADi's trace of these same recursions, every
 * entry of M and h written out (code growing about as nv^2). Here the recursion stays in the C: one
 * loop over the joints, the robot's constants read from a drm_tree table that codegen writes
 * (codegen/tree.py, `python -m codegen.tree`), never restated by hand. Conventions are those of
 * codegen/dynamics.py, so the outputs are the kernels' to rounding:
 * - world-aligned spatial algebra, vectors taken at the world origin, angular part first; joint
 *   i's motion subspace is S_i = (z_i, o_i x z_i) (revolute, axis z_i through o_i) or (0, z_i)
 *   (prismatic);
 * - joint i's child frame is its parent's composed with the fixed placement (translation xyz, then
 *   rotation rot), then the joint's motion (a rotation of q_i about axis, or a translation of q_i
 *   along it);
 * - M(q) q'' + h(q, q') + g(q) + D q' = tau, with the armature added to M's diagonal; damping D is
 *   not in any of these (drm_model's damping table holds it).
 * A robot with mimic joints is a tree plus a coupling (drm_tree_coupling below).
 *
 * Layout: matrices dense and column-major (element (i, j) of M is M[i + j nv]); rotations too
 * (rot[9 i + r + 3 c] is row r, column c of joint i's placement rotation). Units SI.
 * Memory: the caller owns it. drm_tree_work_size(t) doubles of work go with every call; no
 * malloc, no globals, the table is only read, so any number of threads may share one table.
 * Status: DRM_OK (0) or a negative drm_status (status.h): DRM_ERR_NULL for a NULL pointer,
 * DRM_ERR_DIM for a table that is not a tree in topological order (drm_tree_check), or nv outside
 * 1..DRM_MAX_DIM, DRM_ERR_WORKSPACE for nwork < drm_tree_work_size(t), DRM_ERR_DOMAIN for the
 * centre of mass of a tree without mass (drm_tree_com). Inputs are not checked
 * for finiteness: these are the bare loops, the counterpart of a kernel called through its
 * pointer, not of drm_kernel_eval. */
#ifndef DRM_TREE_H
#define DRM_TREE_H

#include <stddef.h>

#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cffi-begin */
/* joint kinds: a revolute joint about +x, +y, +z, -x, -y or -z of its joint frame (the sparse
 * rotations: two columns turn), about any other unit axis, or a prismatic joint along its axis */
enum drm_tree_joint {
  DRM_TREE_REVOLUTE_X = 0,
  DRM_TREE_REVOLUTE_Y = 1,
  DRM_TREE_REVOLUTE_Z = 2,
  DRM_TREE_REVOLUTE_NEG_X = 3,
  DRM_TREE_REVOLUTE_NEG_Y = 4,
  DRM_TREE_REVOLUTE_NEG_Z = 5,
  DRM_TREE_REVOLUTE = 6,
  DRM_TREE_PRISMATIC = 7
};

typedef struct drm_tree {
  const char *name;
  int nv;                /* joints = bodies = coordinates */
  const int *parent;     /* (nv) joint i's parent joint, -1 = the world; parent[i] < i */
  const int *kind;       /* (nv) enum drm_tree_joint */
  const int *placed;     /* (nv) 1 if rot is not the identity (0 skips the product) */
  const double *axis;    /* (3 x nv) unit joint axis in the joint frame */
  const double *rot;     /* (9 x nv) placement rotation, parent link -> joint frame, column-major */
  const double *xyz;     /* (3 x nv) placement translation in the parent link's frame [m] */
  const double *mass;    /* (nv) child link masses [kg] */
  const double *com;     /* (3 x nv) centres of mass in the link frame [m] */
  const double *inertia; /* (6 x nv) rotational inertia about the COM, link frame: xx yy zz xy xz yz [kg m^2] */
  double armature;       /* added to every diagonal entry of M [kg m^2, or kg] */
  double gravity[3];     /* world frame [m/s^2] */
  const double *frame;   /* (9 x nv) or NULL: the rotation from link i's described frame (URDF's) to the
                            table's, column-major, where codegen/tree.py turned it onto a general joint
                            axis (the table's constants are in the turned frame); what LINK_POSES turns
                            back. NULL: every link frame is the described one */
} drm_tree;

/* 0 (DRM_OK) if t is a table these functions can use (a tree in topological order, known kinds,
 * nv in 1..DRM_MAX_DIM), else DRM_ERR_NULL or DRM_ERR_DIM */
int drm_tree_check(const drm_tree *t);
/* doubles of work every call below needs (0 if t is NULL or has nv < 1) */
size_t drm_tree_work_size(const drm_tree *t);
/* q: (nv) in [rad or m]; M: (nv x nv) out, column-major, both triangles [kg m^2] */
int drm_tree_mass_matrix(const drm_tree *t, const double *q, double *M, double *work, size_t nwork);
/* q, qd: (nv) in; h: (nv) out, Coriolis and centrifugal forces [N m] */
int drm_tree_bias(const drm_tree *t, const double *q, const double *qd, double *h, double *work, size_t nwork);
/* q: (nv) in; g: (nv) out, gravity forces [N m] */
int drm_tree_gravity(const drm_tree *t, const double *q, double *g, double *work, size_t nwork);
/* the three at one state, sharing the kinematics and the links' world inertias: M (nv x nv), h,
 * g (nv) out, each the doubles of its own call above */
int drm_tree_mass_bias_gravity(const drm_tree *t, const double *q, const double *qd, double *M, double *h,
                               double *g, double *work, size_t nwork);
/* The recursive halves alone, for a caller that computes the links' world quantities itself (e.g.
 * codegen/tree.py's per-robot bodies function, straight-line code with the constants folded):
 * S: (6 x nv) in, column i = joint i's motion subspace (s_w; s_v) in world axes at the world origin;
 * B: (10 x nv) in, column i = its child link's inertia at the world origin: m [kg], h = m c (3)
 * [kg m], I_O about the origin (xx yy zz xy xz yz) [kg m^2]. Same outputs and work as above; g
 * reads B's first four rows only. */
int drm_tree_mass_matrix_bodies(const drm_tree *t, const double *S, const double *B, double *M, double *work,
                                size_t nwork);
int drm_tree_bias_bodies(const drm_tree *t, const double *S, const double *B, const double *qd, double *h,
                         double *work, size_t nwork);
int drm_tree_gravity_bodies(const drm_tree *t, const double *S, const double *B, double *g, double *work,
                            size_t nwork);
/* Named points, for the Jacobians: point i sits on joint link[i]'s child link (-1: the base,
 * which never moves) at offset[3 i .. 3 i + 2] in that link's frame, the table's (codegen/tree.py
 * turns a link's frame onto a general joint axis and re-expresses the offset in it) [m]. */
#define DRM_TREE_MAX_POINTS 65536
typedef struct drm_tree_points {
  int npoints;           /* 0..DRM_TREE_MAX_POINTS */
  const int *link;       /* (npoints) -1..nv-1 */
  const double *offset;  /* (3 x npoints) [m] */
} drm_tree_points;

/* 0 (DRM_OK) if p is a point table for tree t (drm_tree_check(t) too), else DRM_ERR_NULL or DRM_ERR_DIM */
int drm_tree_points_check(const drm_tree *t, const drm_tree_points *p);
/* J: (6 npoints x nv) out, every point's Jacobian stacked (drm_model.h's JACOBIANS): rows 6i..6i+2
 * point i's linear velocity [m/s per rad/s], rows 6i+3..6i+5 its link's angular velocity, world axes
 * at the point; the kinematics once for every point */
int drm_tree_jacobians(const drm_tree *t, const drm_tree_points *p, const double *q, double *J, double *work,
                       size_t nwork);
/* one point's (point in 0..npoints-1) J: (6 x nv) out, the same rows; the kinematics of the joints
 * up to its link only */
int drm_tree_jacobian(const drm_tree *t, const drm_tree_points *p, int point, const double *q, double *J,
                      double *work, size_t nwork);
/* one point's J' q': a (6) out, its classical acceleration at q'' = 0 [m/s^2] then its link's angular
 * acceleration [rad/s^2] */
int drm_tree_jacobian_dot_qdot(const drm_tree *t, const drm_tree_points *p, int point, const double *q,
                               const double *qd, double *a, double *work, size_t nwork);
/* M (nv x nv) and J (6 npoints x nv) at one q (drm_model.h's MASS_JACOBIANS), one kinematics */
int drm_tree_mass_jacobians(const drm_tree *t, const drm_tree_points *p, const double *q, double *M, double *J,
                            double *work, size_t nwork);
/* M, h, g and J at one state (drm_model.h's DYNAMICS), one kinematics; M, h, g the same doubles as
 * drm_tree_mass_bias_gravity's, J as drm_tree_jacobians' */
int drm_tree_dynamics(const drm_tree *t, const drm_tree_points *p, const double *q, const double *qd, double *M,
                      double *h, double *g, double *J, double *work, size_t nwork);
/* the derivatives of M and J along a direction v (nv) [rad] (drm_model.h's MASS_JACOBIANS_DIR):
 * dM (nv x nv) = sum_k v_k dM/dq_k [kg m^2 per rad], dJ (6 npoints x nv) the same of
 * drm_tree_jacobians' J; v = e_k gives dM/dq_k and dJ/dq_k */
int drm_tree_mass_jacobians_dir(const drm_tree *t, const drm_tree_points *p, const double *q, const double *v,
                                double *dM, double *dJ, double *work, size_t nwork);
/* The kinematic quantities (drm_model.h's POINT_POSITIONS, LINK_POSES, COM, COM_JACOBIAN and
 * COM_JACOBIAN_DOT_QDOT), the same work as above.
 * P: (3 x npoints) out, column i = point i's world position [m] (a point on the base, link -1: its
 * offset) */
int drm_tree_point_positions(const drm_tree *t, const drm_tree_points *p, const double *q, double *P, double *work,
                             size_t nwork);
/* poses: (12 x nv) out, column i = [p (3) [m]; R (9), column-major] of joint i's child link: its world
 * origin and the rotation from its described frame (t->frame) to world axes */
int drm_tree_link_poses(const drm_tree *t, const double *q, double *poses, double *work, size_t nwork);
/* The centre of mass of all the links, c = sum m_i c_i / sum m_i. A tree whose total mass (its
 * mass[] summed in joint order) is not > 0 has none: DRM_ERR_DOMAIN (a kinematics-only tree, whose M
 * is the armature alone and whose h and g are 0, still has every other call).
 * c: (3) out, world [m] */
int drm_tree_com(const drm_tree *t, const double *q, double *c, double *work, size_t nwork);
/* Jc: (3 x nv) out, dc/dq [m/rad, or m/m], world axes */
int drm_tree_com_jacobian(const drm_tree *t, const double *q, double *Jc, double *work, size_t nwork);
/* q, qd: (nv) in; a: (3) out, Jc' q', the centre of mass's acceleration at q'' = 0 [m/s^2] */
int drm_tree_com_jacobian_dot_qdot(const drm_tree *t, const double *q, const double *qd, double *a, double *work,
                                   size_t nwork);
/* Coupled coordinates (URDF mimic joints): the tree's joint j moves as
 * q_tree[j] = multiplier[j] q[source[j]] + offset[j] for the nv coordinates q (each tree joint
 * follows one coordinate; an ordinary joint has multiplier 1, offset 0). The coupled kernels are
 * M = T' M_tree T + armature I, h = T' h_tree, g = T' g_tree, J = J_tree T (the centre of mass's
 * Jc the same), and J' q' the tree's at (T q + offset, T q') (Jc' q' too; the point positions and
 * the centre of mass the tree's at T q + offset), with T the (t->nv x nv) matrix of the
 * multipliers: codegen/emit.py's straight-line kernels of a mimic robot, term for term. LINK_POSES
 * gives the coordinates' own joints' links (`joint`). The table's own armature must then be 0. */
typedef struct drm_tree_coupling {
  int nv;                   /* coordinates, 1..t->nv */
  const int *source;        /* (t->nv) 0..nv-1 */
  const double *multiplier; /* (t->nv) */
  const double *offset;     /* (t->nv) [rad or m] */
  double armature;          /* added to the coupled M's diagonal [kg m^2, or kg] */
  const int *joint;         /* (nv) or NULL: the tree joint that is coordinate i (source[joint[i]] = i,
                               multiplier 1, offset 0); NULL: LINK_POSES refuses (DRM_ERR_NULL) */
} drm_tree_coupling;

/* 0 (DRM_OK) if c is a coupling of tree t (drm_tree_check(t) too), else DRM_ERR_NULL or DRM_ERR_DIM
 * (a joint[] entry that is not its coordinate's tree joint too) */
int drm_tree_coupling_check(const drm_tree *t, const drm_tree_coupling *c);
/* doubles of work drm_tree_kernel needs (0 for a table or point table the checks refuse) */
size_t drm_tree_kernel_work_size(const drm_tree *t, const drm_tree_points *p, const drm_tree_coupling *c);
/* one kernel of drm_model.h's kinds as the loops compute it, with drm_model.h's inputs and outputs:
 * kind DRM_KERNEL_MASS_MATRIX, _BIAS, _GRAVITY, _POINT_POSITIONS, _LINK_POSES, _COM, _COM_JACOBIAN,
 * _COM_JACOBIAN_DOT_QDOT, _JACOBIAN (point 0..npoints-1), _JACOBIAN_DOT_QDOT (point), _JACOBIANS,
 * _MASS_JACOBIANS, _MASS_BIAS_GRAVITY, _DYNAMICS or _MASS_JACOBIANS_DIR (any other:
 * DRM_ERR_NOT_FOUND); in[0] q, in[1] qd (v for _MASS_JACOBIANS_DIR) where the kind takes it, out[0..]
 * as drm_model.h's table, sized by the coordinates (c->nv; t->nv when c is NULL, the coordinates
 * being the tree's joints). What codegen/tree.py's kernel wrappers and a tree-backed drm_model
 * (drm_model.h) call. */
int drm_tree_kernel(const drm_tree *t, const drm_tree_points *p, const drm_tree_coupling *c, int kind, int point,
                    const double *const *in, double *const *out, double *work, size_t nwork);
/* the inputs (*n_in: 1 q, or 2 q and qd) and outputs (*n_out) drm_tree_kernel takes for a kind, as
 * drm_model.h's table says; DRM_ERR_NOT_FOUND (both set to 0) for a kind it does not compute */
int drm_tree_kernel_arity(int kind, int *n_in, int *n_out);
/* cffi-end */

#ifdef __cplusplus
}
#endif
#endif
