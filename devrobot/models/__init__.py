"""Learning models of the reproduced papers (SPEC section 6)."""

from devrobot.models.bal import BAL
from devrobot.models.mrf_som import MRFSOM
from devrobot.models.persist import ModelFileError, load_model, save_model
from devrobot.models.som import SOM

__all__ = ["BAL", "MRFSOM", "SOM", "ModelFileError", "load_model", "save_model"]
