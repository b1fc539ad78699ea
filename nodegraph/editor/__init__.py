"""The Dear PyGui node editor (``passgraph edit``): ``nodegraph.editor.app.run`` opens it.

The one package of the project that imports Dear PyGui. It edits documents
only through ``nodegraph.commands`` and follows them through their signals;
reading, writing, compiling and rendering stay in their own layers.
"""
