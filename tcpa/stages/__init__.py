"""The stages: one entry point per module, each computing a :class:`~tcpa.results.stage.StageResult`
that the caller writes where it wants it (the command line of :mod:`tcpa_cli` is a thin wrapper
around these); the physics and numerics they orchestrate live in the domain packages.

=====================  ===================================================  ===========================
stage                  entry point                                          helpers
=====================  ===================================================  ===========================
fit-fiber              :func:`.fit_fiber.fit_fiber`                         :mod:`tcpa.fitting.torsion`
fit-coupling           :func:`.fit_coupling.fit_coupling`                   :mod:`tcpa.fitting`
bootstrap              :func:`.bootstrap.bootstrap`                         :mod:`tcpa.fitting.resample`
simulate-dma           :func:`.simulate_dma.simulate_dma`                   :mod:`tcpa.solver.protocols`
simulate-isobaric      :func:`.simulate_isobaric.simulate_isobaric`         :mod:`tcpa.solver.protocols`
simulate-isometric     :func:`.simulate_isometric.simulate_isometric`       :mod:`tcpa.solver.protocols`
sweep                  :func:`.sweep.sweep`                                 :mod:`tcpa.coils.work_maps`
design                 :func:`.design.design`                               :mod:`tcpa.coils.coil`
validate               :func:`.validate.validate`                           :mod:`tcpa.validation`
validate-transfer      :func:`.validate_transfer.validate_transfer`         :mod:`tcpa.validation.transfer`
simulate-actuation     :func:`.actuation.simulate_actuation`                :mod:`tcpa.thermal`
fit-thermal            :func:`.fit_thermal.fit_thermal`                     :mod:`tcpa.thermal.identify`
predict                :func:`.predict.predict`                             :mod:`tcpa.validation.apriori`
anneal                 :func:`.anneal.anneal`                               :mod:`tcpa.effects.twist_relaxation`
heating-rate           :func:`.heating_rate.heating_rate`                   :mod:`tcpa.thermal.rates`
=====================  ===================================================  ===========================
"""
