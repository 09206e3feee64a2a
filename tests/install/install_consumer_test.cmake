# ctest install_consumer (labels "install" and "slow": ~10 s idle, 1-2 min loaded): installs the
# build into a temporary prefix, checks the installed layout, builds examples/consumer against it with
# find_package(srmpc CONFIG) and runs it, and (with the Python module) fits y = x0*x1 + x2
# with the installed package. Needs the installed targets (srmpc, the libraries, srmpc_python)
# built and up to date.
# Run as: cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DLIBDIR=lib [-DPYTHON=...
#         -DPYTHON_DIR=lib/python3/dist-packages] [-DCCACHE=...] -P install_consumer_test.cmake
foreach(v BUILD_DIR SOURCE_DIR WORK_DIR LIBDIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "install_consumer_test: -D${v}= is required")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f bin/srmpc
          ${LIBDIR}/libsrmpc_common.a ${LIBDIR}/libsrmpc_sr_engine.a ${LIBDIR}/libsrmpc_rnmpc.a
          ${LIBDIR}/cmake/srmpc/srmpcConfig.cmake ${LIBDIR}/cmake/srmpc/srmpcConfigVersion.cmake
          ${LIBDIR}/cmake/srmpc/srmpcTargets.cmake
          include/srmpc/common/error.h include/srmpc/sr_engine/search.h include/srmpc/qp/solver.h
          include/srmpc/narx/model.h include/srmpc/rnmpc/nmpc.h include/srmpc/esp_model/model.h
          share/srmpc/plots/plot_run.py share/srmpc/plots/srmpc_plots.py
          share/srmpc/models/manifest.json share/srmpc/models/fronts/single_H.json)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()
file(GLOB_RECURSE private_headers ${prefix}/include/target_clones.h)
if(private_headers)
  message(FATAL_ERROR "private headers installed: ${private_headers}")
endif()
message(STATUS "installed layout OK under ${prefix}")

# The installed program runs on its own: it reads an installed front, and a scenario run from a
# folder without models/ takes the shipped models from <prefix>/share/srmpc/models (FindManifest).
run("installed srmpc front show" ${prefix}/bin/srmpc front show ${prefix}/share/srmpc/models/fronts/single_H.json)
execute_process(COMMAND ${prefix}/bin/srmpc scenario --id 1 --controller NMPC_SRM --out ${WORK_DIR}/scenario
                WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK_DIR}/scenario/summary.json)
  message(FATAL_ERROR "installed srmpc scenario failed (${rc}):\n${err}")
endif()

# The consumer project, configured against the prefix only.
set(launcher "")
if(CCACHE)
  set(launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CCACHE})
endif()
run("consumer configure" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK_DIR}/consumer
    -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix} ${launcher})
run("consumer build" ${CMAKE_COMMAND} --build ${WORK_DIR}/consumer)
if(run_output MATCHES "warning:")
  message(FATAL_ERROR "the consumer build warns:\n${run_output}")
endif()
run("consumer run" ${WORK_DIR}/consumer/srmpc_consumer)
message(STATUS "consumer output:\n${run_output}")
if(NOT run_output MATCHES "sr exact: yes" OR NOT run_output MATCHES "qp status: solved")
  message(FATAL_ERROR "unexpected consumer output:\n${run_output}")
endif()

# The installed Python package (when built): import it from the prefix alone and recover the law.
if(PYTHON AND PYTHON_DIR)
  set(script [=[
import numpy as np, srmpc
rng = np.random.default_rng(0)
X = rng.uniform(-2, 2, size=(200, 3))
y = X[:, 0] * X[:, 1] + X[:, 2]
m = srmpc.SymbolicRegressor(niterations=30, populations=6, ncycles_per_iteration=60, maxsize=15,
                            early_stop_condition=1e-24, random_state=7, verbosity=0).fit(X, y)
Xt = rng.uniform(-2, 2, size=(200, 3))
mse = float(np.mean((m.predict(Xt) - (Xt[:, 0] * Xt[:, 1] + Xt[:, 2])) ** 2))
print("python best:", m.best_["equation"], "test mse", mse, "from", srmpc.__file__)
print("python exact:", "yes" if mse < 1e-20 else "no")
]=])
  run("installed python package" ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PYTHON_DIR}
      ${PYTHON} -c "${script}")
  message(STATUS "${run_output}")
  if(NOT run_output MATCHES "python exact: yes" OR NOT run_output MATCHES "${prefix}")
    message(FATAL_ERROR "the installed Python package did not recover the law:\n${run_output}")
  endif()
endif()
