civnav_add_program(civnav-import SOURCES main.cpp importer.cpp spots.cpp DEPS civnav::runtime civnav::displacement)
target_sources(civnav-import PRIVATE images.cpp)  # images: libs/datasets images.h
target_link_libraries(civnav-import PRIVATE civnav::datasets)
