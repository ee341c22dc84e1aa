civnav_add_program(civnav-import SOURCES main.cpp importer.cpp spots.cpp beacons.cpp plaza.cpp rawlog.cpp
  DEPS civnav::runtime civnav::displacement civnav::datasets civnav::sim)
