/*
 * The compiled office-world evaluator (the world of docs/office-world.md).
 *
 * It reproduces the pure-Python reference model (_reference.py with the
 * tick engine bt/_engine.py) exactly: the same SplitMix64 stream, the same
 * order of random draws and the same floating-point operations in the same
 * order, so that both engines give bit-identical episode terms.  Keep every
 * arithmetic expression written as in the Python; the extension is built
 * with -ffp-contract=off so that no multiply-add is fused.
 *
 * Design: the int16 codes (see _codes.py) are compiled once per call into
 * flat per-node arrays in prefix order (a subtree is the index range
 * [i, end[i]), the first child of a control node is i + 1, the next sibling
 * of a child c is end[c]).  Ticking walks the tree iteratively with the
 * parent array (no recursion, so any depth works); halting a subtree is a
 * memset over its range.  Small trees live on the C stack, larger ones in
 * one heap block per call; nothing is allocated per tick.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>
#include <string.h>

/* ---- tables ------------------------------------------------------------
 * The leaf codes and names (_codes.py), the geometry (_geometry.py) and the
 * episode limits (bt/_engine.py) come from the Python tables: setup.py
 * writes them into _tables.h before compiling, floats in hexadecimal so the
 * doubles are identical.  The leaf enum is L_<NAME> (the name upper-cased,
 * without a condition's '?'), in code order.
 */
#include "_tables.h"

enum { HEAD_UP, HEAD_DOWN };
enum { ARM_STRETCHED, ARM_TUCKED, ARM_UP, ARM_DOWN, ARM_PICK, ARM_PLACE };

/* ---- the random stream (must match _stream.py) ------------------------ */

static inline double rnd(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

/* ---- Python's sum() of a list of floats, started from the int 0 ------- */

static inline double py_sum(const double *v, int n)
{
    /* 0 + v[0] is v[0] for the non-negative values summed here */
    double f = v[0];
#if PY_VERSION_HEX >= 0x030C0000
    /* CPython >= 3.12: compensated (Neumaier) summation of floats */
    double c = 0.0;
    for (int i = 1; i < n; i++) {
        double x = v[i];
        double t = f + x;
        if (fabs(f) >= fabs(x))
            c += (f - t) + x;
        else
            c += (x - t) + f;
        f = t;
    }
    if (c != 0.0 && isfinite(c))
        f += c;
#else
    for (int i = 1; i < n; i++)
        f += v[i];
#endif
    return f;
}

/* ---- the world --------------------------------------------------------- */

typedef struct {
    /* failure probabilities */
    double p_loc, p_pick, p_place, p_drop, p_lost;
    int stochastic;
    uint64_t *state;
    int ncubes;
    /* robot */
    int localised, head, arm, holding;
    int visited[3];
    double px, py; /* pose */
    double ex, ey; /* localisation estimate */
    /* cubes: spawn record, own position, whether the position is the record */
    double rec[3][3];
    double own[3][3];
    int shared[3];
    /* feedback values */
    double loc_error;
    double cgd[3]; /* cube_goal_dist */
    double rcd[3]; /* robot_cube_dist */
    double elapsed, failure_pb;
    int manipulating, moving;
} World;

static inline double *cube(World *w, int i) { return w->shared[i] ? w->rec[i] : w->own[i]; }

static inline double d2(double ax, double ay, double bx, double by)
{
    double dx = ax - bx;
    double dy = ay - by;
    return sqrt(dx * dx + dy * dy);
}

static inline double d3(const double *a, const double *b)
{
    double dx = a[0] - b[0];
    double dy = a[1] - b[1];
    double dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

static inline void recompute(World *w)
{
    w->loc_error = d2(w->ex, w->ey, w->px, w->py);
    for (int i = 0; i < w->ncubes; i++)
        w->cgd[i] = d3(cube(w, i), CUBE_GOAL);
    for (int i = 0; i < w->ncubes; i++) {
        const double *c = cube(w, i);
        w->rcd[i] = d2(w->px, w->py, c[0], c[1]);
    }
}

static inline int at(const World *w, double x, double y) { return w->px == x && w->py == y; }

static inline int at_pick_pose(const World *w)
{
    return at(w, PICK_POSES[0][0], PICK_POSES[0][1]) || at(w, PICK_POSES[1][0], PICK_POSES[1][1]) ||
           at(w, PICK_POSES[2][0], PICK_POSES[2][1]);
}

static void feedback(World *w)
{
    if (w->localised) {
        double r1 = rnd(w->state);
        double x = w->px + 0.1 * r1;
        double r2 = rnd(w->state);
        double y = w->py + 0.1 * r2;
        w->ex = x;
        w->ey = y;
    } else {
        double r1 = rnd(w->state);
        double x = w->ex + 1.5 + r1;
        double r2 = rnd(w->state);
        double y = w->ey + 1.5 + r2;
        w->ex = x;
        w->ey = y;
    }
    if (w->holding >= 0) {
        double *c = cube(w, w->holding);
        double hx, hy;
        if (at(w, SPAWN_X, SPAWN_Y)) {
            hx = 0.0; hy = 1.0;
        } else if (at(w, PICK_POSES[0][0], PICK_POSES[0][1]) || at(w, PICK_POSES[1][0], PICK_POSES[1][1])) {
            hx = 0.0; hy = -1.0;
        } else if (at(w, PICK_POSES[2][0], PICK_POSES[2][1])) {
            hx = -1.0; hy = 0.0;
        } else {
            hx = 1.0; hy = 0.0;
        }
        double r;
        r = rnd(w->state);
        c[0] = w->px + 0.3 * hx + (-0.1 + 0.2 * r);
        r = rnd(w->state);
        c[1] = w->py + 0.3 * hy + (-0.1 + 0.2 * r);
        r = rnd(w->state);
        c[2] = 1.3 + 0.1 * r;
    }
    recompute(w);
}

static inline int fails(World *w, double p) { return w->stochastic && rnd(w->state) < p; }

static void world_init(World *w, const double (*spawns)[3], int ncubes)
{
    w->ncubes = ncubes;
    w->localised = 0;
    w->head = HEAD_DOWN;
    w->arm = ARM_STRETCHED;
    w->px = SPAWN_X;
    w->py = SPAWN_Y;
    w->holding = -1;
    w->visited[0] = w->visited[1] = w->visited[2] = 0;
    for (int i = 0; i < ncubes; i++) {
        for (int k = 0; k < 3; k++)
            w->rec[i][k] = w->own[i][k] = spawns[i][k];
        w->shared[i] = 1;
    }
    w->ex = INIT_EST_X;
    w->ey = INIT_EST_Y;
    w->elapsed = 0.0;
    w->failure_pb = 0.0;
    w->manipulating = 0;
    w->moving = 0;
    recompute(w);
}

/* -- skills -- */

static int sk_localise(World *w)
{
    if (fails(w, w->p_loc)) {
        w->localised = 0;
        w->failure_pb += w->p_loc;
    } else {
        w->localised = 1;
    }
    feedback(w);
    w->elapsed += 7.0;
    return w->localised;
}

static int sk_head(World *w, int head)
{
    w->head = head;
    w->elapsed += 2.0;
    return 1;
}

static int sk_arm(World *w, int conf)
{
    w->arm = conf;
    w->elapsed += 3.0;
    if (w->holding >= 0) {
        w->shared[w->holding] = 1; /* the position becomes the spawn record itself */
        w->holding = -1;
    }
    feedback(w);
    return 1;
}

static inline void drop_to_copy(World *w, int i)
{
    w->own[i][0] = w->rec[i][0];
    w->own[i][1] = w->rec[i][1];
    w->own[i][2] = w->rec[i][2];
    w->shared[i] = 0;
}

static inline void lose_cube(World *w)
{
    if (w->holding >= 0) {
        drop_to_copy(w, w->holding);
        w->holding = -1;
    }
}

/* the robot stops at (x, y) and re-estimates its pose there: two draws, x first */
static inline void arrive(World *w, double x, double y)
{
    w->px = x;
    w->py = y;
    double r1 = rnd(w->state);
    double r2 = rnd(w->state);
    w->ex = x + 0.1 * r1;
    w->ey = y + 0.1 * r2;
}

static int sk_move(World *w, double tx, double ty, int safe)
{
    double pastx = w->ex, pasty = w->ey;
    int ok = 0;
    if (w->px == tx && w->py == ty) {
        ok = 1;
    } else if (w->localised && w->head == HEAD_UP && (w->arm == ARM_TUCKED || w->arm == ARM_PICK)) {
        double r = (w->stochastic && !safe) ? rnd(w->state) : 1.0;
        double d = (w->holding >= 0 && !safe) ? w->p_drop : 0.0;
        double l = safe ? 0.0 : w->p_lost;
        double hx = (tx + pastx) / 2.0;
        double hy = (ty + pasty) / 2.0;
        if (r < d * l) {
            arrive(w, hx, hy);
            w->localised = 0;
            lose_cube(w);
            w->failure_pb += d * l;
        } else if (r - d * l < (1.0 - l) * d) {
            w->px = hx;
            w->py = hy;
            lose_cube(w);
            w->failure_pb += (1.0 - l) * d;
        } else if (r - d < l * (1.0 - d)) {
            arrive(w, hx, hy);
            w->localised = 0;
            w->failure_pb += l * (1.0 - d);
        } else {
            arrive(w, tx, ty);
            ok = 1;
        }
    }
    w->elapsed += (d2(w->px, w->py, pastx, pasty) + SAFE_EXTRA_PATH * (double)safe) / SPEED;
    feedback(w);
    return ok;
}

static int sk_pick(World *w)
{
    int ok = 0;
    int ready = w->localised && w->head == HEAD_DOWN && w->arm == ARM_TUCKED &&
                (at_pick_pose(w) || at(w, PLACE_X, PLACE_Y));
    if (ready) {
        int best = 0;
        for (int i = 1; i < w->ncubes; i++)
            if (w->rcd[i] < w->rcd[best])
                best = i;
        if (w->rcd[best] < PICK_REACH) {
            if (fails(w, w->p_pick)) {
                w->failure_pb += w->p_pick;
            } else {
                w->holding = best;
                w->arm = ARM_PICK;
                ok = 1;
            }
        }
    }
    feedback(w);
    w->elapsed += 12.0;
    return ok;
}

static int sk_place(World *w)
{
    int ok = 0;
    int at_pick = at_pick_pose(w);
    int ready = w->localised && w->head == HEAD_DOWN &&
                ((w->arm == ARM_TUCKED && at_pick) || (w->arm == ARM_PICK && at(w, PLACE_X, PLACE_Y)));
    if (ready && w->holding >= 0) {
        if (fails(w, w->p_place)) {
            w->failure_pb += w->p_place;
        } else {
            int i = w->holding;
            w->arm = ARM_PLACE;
            w->holding = -1;
            if (at(w, PLACE_X, PLACE_Y)) {
                w->own[i][0] = CUBE_GOAL[0];
                w->own[i][1] = CUBE_GOAL[1];
                w->own[i][2] = CUBE_GOAL[2];
                w->shared[i] = 0;
            } else {
                drop_to_copy(w, i);
            }
            ok = 1;
        }
    }
    feedback(w);
    w->elapsed += 5.0;
    return ok;
}

static inline void mark_visited(World *w)
{
    for (int k = 0; k < 3; k++)
        if (at(w, PICK_POSES[k][0], PICK_POSES[k][1]))
            w->visited[k] = 1;
}

/* -- conditions -- */

static inline int cube_placed(World *w, int i)
{
    if (i >= w->ncubes)
        return 0;
    const double *c = cube(w, i);
    return c[0] == CUBE_GOAL[0] && c[1] == CUBE_GOAL[1] && c[2] == CUBE_GOAL[2] && w->holding < 0;
}

static int condition(World *w, int leaf)
{
    switch (leaf) {
    case L_HAVE_BLOCK: return w->holding >= 0;
    case L_CUBE0_PLACED: return cube_placed(w, 0);
    case L_CUBE1_PLACED: return cube_placed(w, 1);
    case L_CUBE2_PLACED: return cube_placed(w, 2);
    case L_TASK_DONE: return py_sum(w->cgd, w->ncubes) == 0.0;
    case L_LOCALISED: return w->localised;
    case L_TUCKED: return w->arm == ARM_TUCKED;
    case L_TABLE0_VISITED: return w->visited[0];
    case L_TABLE1_VISITED: return w->visited[1];
    case L_TABLE2_VISITED: return w->visited[2];
    default: return 0; /* unreachable: codes are checked when compiled */
    }
}

static inline int arm_conf(int leaf)
{
    switch (leaf) {
    case L_TUCK: return ARM_TUCKED;
    case L_STRETCH: return ARM_STRETCHED;
    case L_ALL_UP: return ARM_UP;
    default: return ARM_DOWN; /* L_ALL_DOWN */
    }
}

/* the action's reset condition (its kept result is cleared when it holds) */
static int action_reset(const World *w, int leaf)
{
    switch (leaf) {
    case L_LOCALISE: return !w->localised;
    case L_UP: return w->head != HEAD_UP && !w->manipulating;
    case L_DOWN: return w->head != HEAD_DOWN && !w->moving;
    case L_TUCK: case L_STRETCH: case L_ALL_UP: case L_ALL_DOWN: return w->arm != arm_conf(leaf);
    case L_PICK: return w->holding < 0;
    case L_PLACE: return w->holding >= 0;
    default: { /* moves */
        int m = leaf - FIRST_MOVE;
        return !(w->px == MOVE_TARGET[m][0] && w->py == MOVE_TARGET[m][1]);
    }
    }
}

/* the action goes RUNNING */
static inline void action_start(World *w, int leaf)
{
    if (leaf >= L_TUCK && leaf <= L_ALL_DOWN)
        w->manipulating = 1;
    else if (leaf == L_PICK || leaf == L_PLACE)
        w->manipulating = 1;
    else if (leaf >= FIRST_MOVE && leaf <= LAST_MOVE)
        w->moving = 1;
}

/* the skill's transition (then the action's "after" hook) */
static int action_execute(World *w, int leaf)
{
    int ok;
    switch (leaf) {
    case L_LOCALISE: return sk_localise(w);
    case L_UP: return sk_head(w, HEAD_UP);
    case L_DOWN: return sk_head(w, HEAD_DOWN);
    case L_TUCK: case L_STRETCH: case L_ALL_UP: case L_ALL_DOWN:
        w->manipulating = 0;
        return sk_arm(w, arm_conf(leaf));
    case L_PICK:
        w->manipulating = 0;
        ok = sk_pick(w);
        mark_visited(w);
        return ok;
    case L_PLACE:
        w->manipulating = 0;
        return sk_place(w);
    default: { /* moves */
        int m = leaf - FIRST_MOVE;
        w->moving = 0;
        return sk_move(w, MOVE_TARGET[m][0], MOVE_TARGET[m][1], MOVE_SAFE[m]);
    }
    }
}

/* ---- the compiled tree and the tick engine ----------------------------- */

enum { ST_INVALID = 0, ST_SUCCESS = 1, ST_FAILURE = 2, ST_RUNNING = 3 }; /* the values of bt.Status */
#define R_NONE 0 /* an action's kept result before it ever started */
enum { K_SEQ = 0, K_FB = 1, K_PAR = 2, K_COND = 3, K_ACT = 4 };

typedef struct {
    int32_t n;
    /* static (compiled) */
    uint8_t *kind;
    int32_t *end;    /* subtree is [i, end[i]) */
    int32_t *parent; /* -1 for the root */
    int32_t *aux;    /* leaf index, or a Parallel's threshold */
    int32_t *nkids;  /* number of children (control nodes) */
    /* dynamic (per run) */
    uint8_t *status;
    uint8_t *result;
    int32_t *decider;
    int32_t *ok;   /* Parallel: children that succeeded this tick */
    int32_t *fail; /* Parallel: children that failed this tick */
} Tree;

/* bytes per node of all the arrays above */
#define NODE_BYTES (3 * sizeof(uint8_t) + 7 * sizeof(int32_t))

static void tree_carve(Tree *t, char *buf, Py_ssize_t cap)
{
    /* int32 arrays first (alignment), then the byte arrays */
    int32_t *p = (int32_t *)buf;
    t->end = p; p += cap;
    t->parent = p; p += cap;
    t->aux = p; p += cap;
    t->nkids = p; p += cap;
    t->decider = p; p += cap;
    t->ok = p; p += cap;
    t->fail = p; p += cap;
    uint8_t *b = (uint8_t *)p;
    t->kind = b; b += cap;
    t->status = b; b += cap;
    t->result = b;
}

/* Compile codes into t (arrays of capacity >= ncodes).  0 on success, -1 with ValueError set. */
static int tree_compile(Tree *t, const int16_t *codes, Py_ssize_t ncodes)
{
    int32_t n = 0, open = -1;
    for (Py_ssize_t pos = 0; pos < ncodes; pos++) {
        int c = codes[pos];
        if (n > 0 && open < 0) {
            PyErr_Format(PyExc_ValueError,
                         "malformed tree codes: code %d at position %zd follows the end of the root "
                         "(a tree has one root; balance its control nodes and ')')", c, pos);
            return -1;
        }
        if (c == CODE_CLOSE) {
            if (open < 0) {
                PyErr_Format(PyExc_ValueError, "malformed tree codes: ')' at position %zd closes nothing", pos);
                return -1;
            }
            if (t->nkids[open] == 0) {
                PyErr_Format(PyExc_ValueError,
                             "malformed tree codes: ')' at position %zd closes a control node without children", pos);
                return -1;
            }
            t->end[open] = n;
            open = t->parent[open];
            continue;
        }
        int32_t i = n;
        t->parent[i] = open;
        t->nkids[i] = 0;
        if (open >= 0)
            t->nkids[open]++;
        if (c == CODE_SEQ || c == CODE_FB) {
            t->kind[i] = c == CODE_SEQ ? K_SEQ : K_FB;
            t->aux[i] = 0;
            open = i;
        } else if (c == CODE_PAR) {
            if (pos + 1 >= ncodes) {
                PyErr_Format(PyExc_ValueError,
                             "malformed tree codes: Parallel at position %zd has no threshold code", pos);
                return -1;
            }
            int z = codes[++pos];
            if (z < 0) {
                PyErr_Format(PyExc_ValueError,
                             "malformed tree codes: Parallel at position %zd has a negative threshold %d", pos - 1, z);
                return -1;
            }
            t->kind[i] = K_PAR;
            t->aux[i] = z;
            open = i;
        } else if (c >= LEAF_BASE && c < LEAF_BASE + N_LEAVES) {
            int leaf = c - LEAF_BASE;
            t->kind[i] = leaf < FIRST_ACTION ? K_COND : K_ACT;
            t->aux[i] = leaf;
            t->end[i] = i + 1;
        } else {
            PyErr_Format(PyExc_ValueError,
                         "malformed tree codes: unknown code %d at position %zd (known: 0-3 and %d-%d)", c, pos,
                         LEAF_BASE, LEAF_BASE + N_LEAVES - 1);
            return -1;
        }
        n++;
    }
    if (n == 0) {
        PyErr_SetString(PyExc_ValueError, "malformed tree codes: the tree is empty");
        return -1;
    }
    if (open >= 0) {
        PyErr_Format(PyExc_ValueError, "malformed tree codes: control node at index %d is never closed", (int)open);
        return -1;
    }
    t->n = n;
    return 0;
}

static inline void tree_reset(Tree *t)
{
    memset(t->status, ST_INVALID, (size_t)t->n);
    memset(t->result, R_NONE, (size_t)t->n);
    memset(t->decider, 0xFF, (size_t)t->n * sizeof(int32_t)); /* -1 */
}

/* halting: the whole subtree becomes INVALID, its control nodes forget their decider */
static inline void halt(Tree *t, int32_t c)
{
    int32_t e = t->end[c];
    memset(t->status + c, ST_INVALID, (size_t)(e - c));
    memset(t->decider + c, 0xFF, (size_t)(e - c) * sizeof(int32_t));
}

/* The kept-result rule of an action, as bt.KeptAction defines it for the Python engines: ticked while
 * not RUNNING, the kept result is cleared if the reset condition holds; then a cleared result starts
 * the skill (RUNNING), a RUNNING one runs it (SUCCESS/FAILURE), a kept SUCCESS/FAILURE is returned. */
static inline int tick_action(Tree *t, World *w, int32_t i)
{
    int leaf = t->aux[i];
    if (t->status[i] != ST_RUNNING && action_reset(w, leaf))
        t->result[i] = R_NONE;
    int r = t->result[i];
    if (r == R_NONE) {
        action_start(w, leaf);
        r = ST_RUNNING;
    } else if (r == ST_RUNNING) {
        r = action_execute(w, leaf) ? ST_SUCCESS : ST_FAILURE;
    }
    t->result[i] = (uint8_t)r;
    return r;
}

/* Tick the root once (iteratively: descend to a leaf, then climb while nodes finish). */
static int tick(Tree *t, World *w)
{
    const uint8_t *kind = t->kind;
    const int32_t *end = t->end;
    const int32_t *parent = t->parent;
    uint8_t *status = t->status;
    int32_t i = 0;
    int s;
    for (;;) {
        /* descend from node i */
        while (kind[i] <= K_PAR) {
            if (kind[i] == K_PAR)
                t->ok[i] = t->fail[i] = 0;
            i++; /* first child */
        }
        s = kind[i] == K_COND ? (condition(w, t->aux[i]) ? ST_SUCCESS : ST_FAILURE) : tick_action(t, w, i);
        status[i] = (uint8_t)s;
        /* climb: node i has finished with status s */
        for (;;) {
            if (i == 0)
                return s;
            int32_t p = parent[i];
            int32_t next = end[i];
            int32_t pend = end[p];
            int pk = kind[p];
            if (pk != K_PAR) {
                int stop_on = pk == K_SEQ ? ST_FAILURE : ST_SUCCESS;
                if (s == ST_RUNNING || s == stop_on) {
                    if (i != t->decider[p]) {
                        for (int32_t c = next; c < pend; c = end[c])
                            if (status[c] != ST_INVALID)
                                halt(t, c);
                    }
                    t->decider[p] = i;
                } else if (next < pend) {
                    i = next;
                    goto descend;
                } else {
                    t->decider[p] = i; /* nobody decided: the last child, halt nothing */
                    /* s is already the default result (SUCCESS for a sequence, FAILURE for a fallback) */
                }
            } else {
                if (s == ST_SUCCESS)
                    t->ok[p]++;
                else if (s == ST_FAILURE)
                    t->fail[p]++;
                if (next < pend) {
                    i = next;
                    goto descend;
                }
                int32_t z = t->aux[p];
                if (t->ok[p] >= z)
                    s = ST_SUCCESS;
                else if (t->fail[p] > t->nkids[p] - z)
                    s = ST_FAILURE;
                else
                    s = ST_RUNNING;
                if (s != ST_RUNNING) {
                    for (int32_t c = p + 1; c < pend; c = end[c])
                        if (status[c] == ST_RUNNING)
                            halt(t, c);
                }
            }
            status[p] = (uint8_t)s;
            i = p;
        }
    descend:;
    }
}

/* One episode, ended as bt.tick_episode ends it (the limits from bt/_engine.py); returns the ticks made. */
static int run_episode(Tree *t, World *w)
{
    int failures = 0, streak = 0;
    tree_reset(t);
    for (int k = 1; k <= MAX_TICKS; k++) {
        int s = tick(t, w);
        if (s == ST_FAILURE) {
            failures++;
            streak = 0;
            if (failures >= MAX_FAILURES)
                return k;
        } else if (s == ST_SUCCESS) {
            streak++;
            if (streak >= SUCCESS_STREAK)
                return k;
        } else {
            streak = 0;
        }
    }
    return MAX_TICKS;
}

static PyObject *episode_tuple(const World *w, int ticks)
{
    double gsum = py_sum(w->cgd, w->ncubes);
    int placed = 0;
    for (int i = 0; i < w->ncubes; i++)
        placed += w->cgd[i] == 0.0;
    double v[7] = {gsum, w->loc_error, py_sum(w->rcd, w->ncubes), w->elapsed, w->failure_pb,
                   (double)placed, (double)(w->holding >= 0)};
    PyObject *tup = PyTuple_New(9);
    if (tup == NULL)
        return NULL;
    for (int k = 0; k < 7; k++) {
        PyObject *f = PyFloat_FromDouble(v[k]);
        if (f == NULL) {
            Py_DECREF(tup);
            return NULL;
        }
        PyTuple_SET_ITEM(tup, k, f);
    }
    PyObject *completed = gsum == 0.0 ? Py_True : Py_False;
    Py_INCREF(completed);
    PyTuple_SET_ITEM(tup, 7, completed);
    PyObject *nt = PyLong_FromLong(ticks);
    if (nt == NULL) {
        Py_DECREF(tup);
        return NULL;
    }
    PyTuple_SET_ITEM(tup, 8, nt);
    return tup;
}

#define STACK_NODES 512

static PyObject *fast_run(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 4) {
        PyErr_Format(PyExc_TypeError, "run(codes, scenario, probs, seed) takes 4 arguments (%zd given)", nargs);
        return NULL;
    }
    Py_buffer view;
    if (PyObject_GetBuffer(args[0], &view, PyBUF_SIMPLE) < 0)
        return NULL;
    PyObject *out = NULL;
    char *heap = NULL;
    if (view.len % 2 != 0) {
        PyErr_Format(PyExc_ValueError, "malformed tree codes: %zd bytes is not a whole number of int16 codes",
                     view.len);
        goto done;
    }
    long scenario = PyLong_AsLong(args[1]);
    if (scenario == -1 && PyErr_Occurred())
        goto done;
    if (scenario < 1 || scenario > 3) {
        PyErr_Format(PyExc_ValueError, "office scenario must be 1, 2 or 3, not %ld", scenario);
        goto done;
    }
    double p[5];
    {
        PyObject *seq = PySequence_Fast(args[2], "probs must be a sequence of 5 probabilities");
        if (seq == NULL)
            goto done;
        if (PySequence_Fast_GET_SIZE(seq) != 5) {
            Py_DECREF(seq);
            PyErr_SetString(PyExc_ValueError, "probs must be (p_loc, p_pick, p_place, p_drop, p_lost)");
            goto done;
        }
        for (int k = 0; k < 5; k++) {
            p[k] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, k));
            if (p[k] == -1.0 && PyErr_Occurred()) {
                Py_DECREF(seq);
                goto done;
            }
        }
        Py_DECREF(seq);
    }
    if (!PyLong_Check(args[3])) {
        PyErr_SetString(PyExc_TypeError, "seed must be an int");
        goto done;
    }
    /* the reference masks the seed to 64 bits (seed & (2**64 - 1)) */
    uint64_t state = (uint64_t)PyLong_AsUnsignedLongLongMask(args[3]);
    if (PyErr_Occurred())
        goto done;

    Py_ssize_t ncodes = view.len / 2;
    int16_t codes_small[STACK_NODES];
    const int16_t *codes;
    char stackbuf[STACK_NODES * NODE_BYTES + 16];
    char *buf;
    Py_ssize_t cap = ncodes > 0 ? ncodes : 1;
    if (cap <= STACK_NODES) {
        /* copy: the buffer need not be 2-byte aligned */
        memcpy(codes_small, view.buf, (size_t)view.len);
        codes = codes_small;
        buf = stackbuf;
    } else {
        if ((size_t)cap > ((size_t)PY_SSIZE_T_MAX - (size_t)view.len) / (NODE_BYTES + 1)) {
            PyErr_NoMemory();
            goto done;
        }
        heap = PyMem_Malloc((size_t)cap * NODE_BYTES + (size_t)view.len + 16);
        if (heap == NULL) {
            PyErr_NoMemory();
            goto done;
        }
        buf = heap;
        int16_t *cp = (int16_t *)(heap + (size_t)cap * NODE_BYTES + (16 - ((size_t)cap * NODE_BYTES) % 16) % 16);
        memcpy(cp, view.buf, (size_t)view.len);
        codes = cp;
    }
    /* align the node arrays */
    {
        uintptr_t a = (uintptr_t)buf;
        buf += (8 - a % 8) % 8;
    }
    Tree t;
    tree_carve(&t, buf, cap);
    if (tree_compile(&t, codes, ncodes) < 0)
        goto done;

    World w;
    w.p_loc = p[0];
    w.p_pick = p[1];
    w.p_place = p[2];
    w.p_drop = p[3];
    w.p_lost = p[4];
    w.stochastic = p[0] != 0.0 || p[1] != 0.0 || p[2] != 0.0 || p[3] != 0.0 || p[4] != 0.0;
    w.state = &state;

    int nruns = scenario == 2 ? 3 : 1;
    out = PyList_New(nruns);
    if (out == NULL)
        goto done;
    for (int r = 0; r < nruns; r++) {
        if (scenario == 1)
            world_init(&w, CUBE_SPAWNS, 1);
        else if (scenario == 2)
            world_init(&w, CUBE_SPAWNS + r, 1);
        else
            world_init(&w, CUBE_SPAWNS, 3);
        int ticks = run_episode(&t, &w);
        PyObject *tup = episode_tuple(&w, ticks);
        if (tup == NULL) {
            Py_CLEAR(out);
            goto done;
        }
        PyList_SET_ITEM(out, r, tup);
    }
done:
    if (heap != NULL)
        PyMem_Free(heap);
    PyBuffer_Release(&view);
    return out;
}

/* encode(tokens, table) -> bytes: the int16 codes of tokens, each looked up in
 * table (_codes.CODES, the single source of the code numbers).  A token that
 * is not in the table (a Parallel, or an unknown name) raises KeyError; the
 * caller (_codes.encode) then takes its general path. */
static PyObject *fast_encode(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 2) {
        PyErr_Format(PyExc_TypeError, "encode(tokens, table) takes 2 arguments (%zd given)", nargs);
        return NULL;
    }
    if (!PyDict_Check(args[1])) {
        PyErr_SetString(PyExc_TypeError, "encode: table must be a dict");
        return NULL;
    }
    PyObject *seq = PySequence_Fast(args[0], "encode: tokens must be a sequence of strings");
    if (seq == NULL)
        return NULL;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
    PyObject **items = PySequence_Fast_ITEMS(seq);
    PyObject *out = PyBytes_FromStringAndSize(NULL, n * 2);
    if (out == NULL) {
        Py_DECREF(seq);
        return NULL;
    }
    char *dst = PyBytes_AS_STRING(out);
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *v = PyDict_GetItemWithError(args[1], items[k]);
        if (v == NULL) {
            if (!PyErr_Occurred())
                PyErr_SetObject(PyExc_KeyError, items[k]);
            goto fail;
        }
        long c = PyLong_AsLong(v);
        if (c == -1 && PyErr_Occurred())
            goto fail;
        if (c < INT16_MIN || c > INT16_MAX) {
            PyErr_SetString(PyExc_OverflowError, "encode: code does not fit in int16");
            goto fail;
        }
        int16_t c16 = (int16_t)c;
        memcpy(dst + 2 * k, &c16, 2);
    }
    Py_DECREF(seq);
    return out;
fail:
    Py_DECREF(seq);
    Py_DECREF(out);
    return NULL;
}

static PyMethodDef fast_methods[] = {
    {"run", (PyCFunction)(void (*)(void))fast_run, METH_FASTCALL,
     "run(codes, scenario, probs, seed) -> list of run tuples\n\n"
     "Simulate the tree given as int16 codes (_codes.encode) in the office world.\n"
     "One tuple per run (scenario 2: three runs, cube at A, B, C, from one stream):\n"
     "(cube_goal_dist, loc_error, robot_cube_dist, elapsed, failure_pb, cubes_placed,\n"
     " holding, completed, ticks).  probs = (p_loc, p_pick, p_place, p_drop, p_lost)."},
    {"encode", (PyCFunction)(void (*)(void))fast_encode, METH_FASTCALL,
     "encode(tokens, table) -> bytes: int16 codes of tokens looked up in table (KeyError on a miss)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef fast_module = {
    PyModuleDef_HEAD_INIT, "_fast",
    "Compiled office-world evaluator (bit-identical to the Python reference model).", -1, fast_methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__fast(void)
{
    PyObject *m = PyModule_Create(&fast_module);
    if (m == NULL)
        return NULL;
    PyObject *names = PyTuple_New(N_LEAVES);
    if (names == NULL)
        goto fail;
    for (int i = 0; i < N_LEAVES; i++) {
        PyObject *s = PyUnicode_FromString(LEAF_NAMES[i]);
        if (s == NULL) {
            Py_DECREF(names);
            goto fail;
        }
        PyTuple_SET_ITEM(names, i, s);
    }
    if (PyModule_AddObject(m, "LEAF_NAMES", names) < 0) {
        Py_DECREF(names);
        goto fail;
    }
    if (PyModule_AddIntConstant(m, "LEAF_BASE", LEAF_BASE) < 0 || PyModule_AddIntConstant(m, "MAX_TICKS", MAX_TICKS) < 0)
        goto fail;
    return m;
fail:
    Py_DECREF(m);
    return NULL;
}
