civnav_add_program(civnav-import SOURCES main.cpp importer.cpp spots.cpp DEPS civnav::runtime civnav::displacement)
