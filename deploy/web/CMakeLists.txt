# deploy/web/: brids_web, the Foxglove WebSocket endpoint and dashboard of a live run
# (README.md). The run view and the server are libraries without DDS; the node is thin.
find_package(websocketpp REQUIRED)  # Debian libwebsocketpp-dev, on standalone Asio (libasio-dev)
find_package(nlohmann_json 3 REQUIRED)
find_path(BRIDS_ASIO_INCLUDE_DIR asio.hpp REQUIRED)

brids_library(brids_web_view SOURCES run_view.cpp
  DEPS brids_config_proto brids_dds nlohmann_json::nlohmann_json)

brids_library(brids_web_server SOURCES foxglove_server.cpp
  DEPS websocketpp::websocketpp nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(brids_web_server SYSTEM PUBLIC "${BRIDS_ASIO_INCLUDE_DIR}")
target_compile_definitions(brids_web_server PUBLIC ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_)
# websocketpp 0.8.2 (Debian 12) names its constructors with template ids, which C++20 forbids:
# its one translation unit is C++17 (the header it implements is plain C++17).
set_target_properties(brids_web_server PROPERTIES CXX_STANDARD 17)

# The page and its script go into the binary; editing them re-runs this configure step.
set(assets dashboard.html dashboard.js)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${assets})
file(READ dashboard.html BRIDS_DASHBOARD_HTML)
file(READ dashboard.js BRIDS_DASHBOARD_JS)
foreach(text BRIDS_DASHBOARD_HTML BRIDS_DASHBOARD_JS)
  string(FIND "${${text}}" ")BRIDS_WEB_ASSET" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "deploy/web: an asset contains the raw-string delimiter )BRIDS_WEB_ASSET")
  endif()
endforeach()
configure_file(web_assets.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp" @ONLY)

brids_library(brids_web_node SOURCES web_node.cpp "${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp"
  DEPS brids_web_view brids_web_server brids_teleop_node brids_dds)
brids_executable(brids_web SOURCES web_main.cpp DEPS brids_web_node)

brids_test(brids_web_unit_tests SOURCES run_view_test.cpp foxglove_server_test.cpp
  DEPS brids_web_view brids_web_server LABEL unit)
