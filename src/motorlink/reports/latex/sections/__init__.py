"""The sections of the derivation report, one module each, in report order."""
