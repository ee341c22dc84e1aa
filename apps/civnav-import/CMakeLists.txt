civnav_add_program(civnav-import
  SOURCES main.cpp importer.cpp spots.cpp carmen.cpp images.cpp beacons.cpp plaza.cpp rawlog.cpp
  DEPS civnav::runtime civnav::displacement civnav::datasets civnav::features civnav::sim)
