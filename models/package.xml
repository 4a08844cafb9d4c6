<?xml version="1.0"?>
<package format="2">
  <name>hrsf_models</name>
  <version>0.1.0</version>
  <description>
    Models of the HRSF-Drake cell, authored in this repository from published data: the KUKA LBR
    iiwa 7 R800 and the Universal Robots UR5e, each with a screwdriver, the screwing cell (table, engine block, camera mount, laser
    scanner plane) and the ISO/TS 15066 mannequin. Trained perception weights live in perception/.
  </description>
  <maintainer email="dev@hrsf-drake.local">HRSF-Drake developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
