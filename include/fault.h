/* fault.h: the kinds of numerical trouble that stop a run (exit 3 with a
 * dump, docs/reliability.md).  Each module records the first fault it sees
 * by kind; sim_step names it on every rank that saw one. */
#ifndef SHEARCELL_FAULT_H
#define SHEARCELL_FAULT_H

typedef enum {
    FAULT_NONE = 0,
    FAULT_OVERLAP,            /* a contact beyond safety.max_overlap */
    FAULT_NONFINITE_FORCE,    /* a disc's force or torque sum is NaN or infinite */
    FAULT_LEFT_CHANNEL,       /* a disc moved past a wall */
    FAULT_RUNAWAY_STEP,       /* a step longer than half the skin (or 0.075 d) */
    FAULT_STRIP_JUMP,         /* a disc jumped further than one strip (migration) */
    FAULT_FIXED_OVERFLOW,     /* a sum too large for the fixed-point accumulators */
    FAULT_LUB_NOT_CONVERGED,  /* scheme 2: the implicit solve did not converge */
    FAULT_NONFINITE_POSITION, /* a disc's position is NaN or infinite */
} fault_type;

/* What the run's log says for a kind. */
static inline const char *fault_name(fault_type kind)
{
    switch (kind) {
    case FAULT_OVERLAP: return "overlap beyond safety.max_overlap";
    case FAULT_NONFINITE_FORCE: return "non-finite force";
    case FAULT_LEFT_CHANNEL: return "disc left the channel";
    case FAULT_RUNAWAY_STEP: return "runaway displacement in one step (more than half the skin, or 0.075 d)";
    case FAULT_STRIP_JUMP: return "disc jumped further than one strip";
    case FAULT_FIXED_OVERFLOW: return "sum too large for the fixed-point accumulators";
    case FAULT_LUB_NOT_CONVERGED: return "lubrication solve did not converge";
    case FAULT_NONFINITE_POSITION: return "non-finite position";
    case FAULT_NONE: break;
    }
    return "unknown";
}

#endif
