"""The 3-D view (:class:`app.views.scene.view.SceneView`), its geometry, palette and image output."""

from app.views.scene._deferred_pyplot import defer_agg, defer_pyplot

defer_pyplot()  # before any module of the package imports pyvista (see _deferred_pyplot)
defer_agg()
