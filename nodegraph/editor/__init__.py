"""The Dear PyGui node editor (``passgraph edit``): ``nodegraph.editor.app.run`` opens it.

The one package of the project that imports Dear PyGui, and only in its
window modules: the edit actions (``actions``), the document session
(``session``), the editor's own files (``files``), the callback guard
(``guard``), the display check (``display``) and the layout (``layout``)
import no GUI and are tested without one. It edits documents only through
``nodegraph.commands``, run by ``nodegraph.undo``, and follows them through
their signals; reading, writing, compiling and rendering stay in their own
layers.
"""
