"""Bodhi's Python client: REST renders with stages as numpy arrays, WebSocket sessions.

    from bodhi_client import Client
    c = Client("http://127.0.0.1:8080")
    r = c.render(size=(320, 180), stages=["depth", "normals", "final"])
    r["depth"]      # (180, 320) float32, linear view depth in view units
"""
from .client import ENDPOINTS, STAGE_CHANNELS, Client, RenderResult, StageImage, decode_image
from .errors import BodhiError
from .exr import ExrError, ExrImage, read_exr
from .schema import Knob, Range, Schema
from .session import AsyncSession, Frame, Session, parse_frame

__version__ = "0.1.0"
__all__ = ["Client", "RenderResult", "StageImage", "BodhiError", "Schema", "Knob", "Range",
           "Session", "AsyncSession", "Frame", "parse_frame", "read_exr", "ExrImage", "ExrError",
           "decode_image", "ENDPOINTS", "STAGE_CHANNELS", "__version__"]
