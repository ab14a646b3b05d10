"""shearcell-post: post-processing of shearcell ``timeseries.h5`` files.

See docs/post.md for the commands, the definitions (shared/MODEL.md) and the
error-bar, drift and fit methods.
"""

__version__ = "0.1.0"
