# src/render: sources of the bhl library
target_sources(bhl PRIVATE mesh_import.c)
# scene (GL-free), GL back end (OSMesa), HUD (FreeType), PNG (libpng), video (ffmpeg)
target_sources(bhl PRIVATE scene.c gl_osmesa.c hud.c image_png.c video.c render.c)
