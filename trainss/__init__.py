"""trainss: lateral dynamics of trains and train-like chains of rigid bodies in confined flow.

The model is the lumped-parameter Timoshenko-beam (LTB) train of Sakuma,
Paidoussis & Price (2008). Everything public is re-exported here.
"""

from .errors import *  # noqa: F401,F403
from .parameters import *  # noqa: F401,F403
from .presets import *  # noqa: F401,F403
from .model import *  # noqa: F401,F403
from .plant import *  # noqa: F401,F403
from .norms import *  # noqa: F401,F403
from .solvers import *  # noqa: F401,F403
from .stability import *  # noqa: F401,F403
from .waves import *  # noqa: F401,F403
from .forcing import *  # noqa: F401,F403
from .response import *  # noqa: F401,F403
from .comfort import *  # noqa: F401,F403
from .buffeting import *  # noqa: F401,F403
from .lti import *  # noqa: F401,F403
from .sweep import *  # noqa: F401,F403
from .design import *  # noqa: F401,F403
from .active import *  # noqa: F401,F403
from .report import *  # noqa: F401,F403
from . import parameters, presets, model, plant as _plant_module  # noqa: F401

__version__ = "0.1.0"
