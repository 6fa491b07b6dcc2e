"""fictload: joint constraint loads of serial chains in DH notation via fictitious joints."""

__version__ = "0.1.0"
