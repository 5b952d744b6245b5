# vigil_client: a Python client for vigild (proto/vigil/v1/vigil.proto).
# Needs only grpcio and protobuf; the stubs are generated, not shipped
# (vigil_client.stubs.generate, or client/python/generate.sh).
from .client import Client, VigilError
from .stubs import generate as generate_stubs

__all__ = ["Client", "VigilError", "generate_stubs"]
