"""Transcription: specs, collocation schemes, terms, edges and phases written into an NLP.

Imports only ``robot`` and the lower layers: nothing here knows of results or planning.
"""
