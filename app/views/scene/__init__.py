"""The 3-D view (:class:`app.views.scene.view.SceneView`), its geometry, palette and image output."""
