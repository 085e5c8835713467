# lander_render: Gymnasium-style frames of a LunarLander (Cairo), PNG in and out, and animated
# GIF recordings (giflib). Depends on the simulator only; the server and the CLIs use it.
add_library(lander_render
  frame_renderer.cc
  gif_recorder.cc
  png_codec.cc
  recording.cc
)
target_include_directories(lander_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_render PUBLIC lander_sim PRIVATE PkgConfig::CAIRO GIF::GIF box2d::box2d)

# A still of a recording (e.g. the README's landing frame). A developer tool: not installed.
add_executable(lander-gif-frame tools/gif_frame_main.cc)
target_link_libraries(lander-gif-frame PRIVATE lander_render CLI11::CLI11)
