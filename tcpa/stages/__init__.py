"""The stages: one entry point per module, each computing a result and writing it where the
caller asks (the command line of :mod:`tcpa_cli` is a thin wrapper around these).

=====================  ==========================================  =============================
stage                  entry point                                 helpers
=====================  ==========================================  =============================
fit-fiber              :func:`.fit_fiber.fit_fiber`                :mod:`tcpa.fitting.torsion`
fit-coupling           :func:`.fit_coupling.fit_coupling`          :mod:`tcpa.fitting`
bootstrap              :func:`.bootstrap.bootstrap`                :mod:`tcpa.fitting.resample`
simulate-dma           :func:`.simulate.simulate_dma`              :mod:`tcpa.physics.protocols`
simulate-isobaric      :func:`.simulate.simulate_isobaric`         :mod:`tcpa.physics.protocols`
sweep                  :func:`.sweep.sweep`                        :mod:`tcpa.design.work_maps`
design                 :func:`.design.design`                      :mod:`tcpa.design.coil`
validate               :func:`.validate.validate`                  :mod:`tcpa.validation.fits`
simulate-actuation     :func:`.actuation.simulate_actuation`       :mod:`tcpa.thermal`
fit-thermal            :func:`.fit_thermal.fit_thermal`            :mod:`tcpa.thermal.identify`
=====================  ==========================================  =============================
"""
