# protocol: the FrameDesc / FrameImage schema and its validation. Links neither GL nor HTTP.
add_library(bodhi_protocol INTERFACE)
target_include_directories(bodhi_protocol INTERFACE ${CMAKE_SOURCE_DIR})
