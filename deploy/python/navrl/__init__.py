"""navrl in Python: trained networks in PyTorch and experience logs as numpy.

  navrl.load_policy_file(path)   -> PolicyFile(encoder, policy, config, counters)
  navrl.nets                     VaeEncoder, PolicyNet, policy_from_blob, encoder_from_blob
  navrl.log.open(path)           -> Log: topics, counts(), messages(...), experience()
  navrl.cdr.decode(type, bytes)  -> dict of one DDS sample
  navrl.messages                 chunk/depth/weights shapes and integrity checks
  navrl.sections                 the checkpoint container format

See deploy/python/README.md.
"""

from . import cdr, log, messages, nets, sections
from .cdr import CdrError
from .log import LogError
from .nets import BlobError
from .policy_file import PolicyFile, PolicyFileError, load_policy_file
from .sections import SectionsError

__all__ = ["cdr", "log", "messages", "nets", "sections", "CdrError", "LogError", "BlobError",
           "PolicyFile", "PolicyFileError", "load_policy_file", "SectionsError"]
