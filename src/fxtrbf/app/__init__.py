"""The application layer: scenario files, ``reproduce``, ``track`` and the command line.

It sits on top of the library (model, reference, controllers, simulator, result, metrics,
plots, playback) and the library never imports it.
"""
