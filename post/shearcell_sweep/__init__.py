"""shearcell-sweep: parameter sweeps of bin/shearcell.

Expands a grid (mu_p x gamma0 x J x seed, or any configuration keys) from a
small sweep file into one configuration and one directory per point, runs the
points in a resumable local queue or writes a SLURM job-array script, and
gathers the finished runs with bin/shearcell-post.  See docs/workflow.md.
"""

__version__ = "0.1.0"

# exit codes shared with bin/shearcell
EXIT_OK = 0
EXIT_RUNTIME = 1
EXIT_USAGE = 2
EXIT_CHECKPOINTED = 75
