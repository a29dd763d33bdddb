// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFVolumeRepresentation
 * @brief   ParaView representation "RBF Volume": ray casts an RBF octree with vtkRBFVolumeMapper
 *
 * Input: the vtkHyperTreeGrid that vtkRBFOctreeFitter / vtkRBFOctreeReader produce (see
 * vtkRBFOctreeConverter). The grid is delivered to the rendering processes as-is (builtin:
 * the same process; client-server: the server renders, the client gets the outline), and
 * drawn by a vtkRBFVolumeMapper inside ParaView's vtkPVLODVolume actor.
 *
 * The colour and opacity come from the vtkVolumeProperty that vtkVolumeRepresentation
 * owns, i.e. from ParaView's colour-map and opacity editors (LookupTable and
 * ScalarOpacityFunction properties); the mapped scalar is the reconstructed function itself,
 * so the colour array only serves to give the lookup table a name and a range.
 *
 * Shading, blend mode and iso values go to the property/mapper as for ParaView's "Volume"
 * representation; the mapper's own parameters (backend, reconstruction blending, maximum
 * level, view-dependent level of detail, sample distance) are forwarded unchanged.
 */

#ifndef vtkRBFVolumeRepresentation_h
#define vtkRBFVolumeRepresentation_h

#include "RBFVolumeParaViewRepresentationModule.h" // For export macro
#include "vtkNew.h"                                // For vtkNew
#include "vtkSmartPointer.h"                       // For vtkSmartPointer
#include "vtkVolumeRepresentation.h"

class vtkHyperTreeGrid;
class vtkPolyDataMapper;
class vtkRBFVolumeMapper;

class RBFVOLUMEPARAVIEWREPRESENTATION_EXPORT vtkRBFVolumeRepresentation
  : public vtkVolumeRepresentation
{
public:
  static vtkRBFVolumeRepresentation* New();
  vtkTypeMacro(vtkRBFVolumeRepresentation, vtkVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  int ProcessViewRequest(vtkInformationRequestKey* requestType, vtkInformation* inInfo,
    vtkInformation* outInfo) override;

  ///@{
  /**
   * Forwarded to the vtkVolumeProperty (lighting of the analytic-gradient shading).
   */
  void SetAmbient(double);
  void SetDiffuse(double);
  void SetSpecular(double);
  void SetSpecularPower(double);
  void SetShade(bool);
  ///@}

  ///@{
  /**
   * Iso values for the isosurface blend mode (vtkVolumeProperty::GetIsoSurfaceValues).
   */
  void SetIsosurfaceValue(int i, double value);
  void SetNumberOfIsosurfaces(int number);
  ///@}

  /**
   * vtkVolumeMapper::BlendModes value: composite, maximum / minimum intensity, isosurface.
   */
  void SetBlendMode(int mode);

  ///@{
  /**
   * Forwarded to vtkRBFVolumeMapper (see its documentation for meaning and defaults).
   */
  void SetBackend(int backend);
  void SetReconstructionBlend(int samples);
  void SetMaximumLevel(int level);
  void SetLevelOfDetail(bool on);
  void SetLODDistance(double distance);
  void SetLODMaximumReduction(int levels);
  void SetSampleDistance(double distance);
  void SetAutoAdjustSampleDistances(bool on);
  void SetJittering(bool on);
  ///@}

  /**
   * The mapper, for scripts that need a setting not exposed as a property.
   */
  vtkRBFVolumeMapper* GetVolumeMapper();

  /**
   * Name of the backend that drew the last frame: "CPU", "CUDA", or "" before the first
   * frame or after a failed one.
   */
  const char* GetLastBackendUsed();

protected:
  vtkRBFVolumeRepresentation();
  ~vtkRBFVolumeRepresentation() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  bool AddToView(vtkView* view) override;
  bool RemoveFromView(vtkView* view) override;

  vtkSmartPointer<vtkHyperTreeGrid> Cache;
  vtkNew<vtkRBFVolumeMapper> VolumeMapper;
  vtkNew<vtkPolyDataMapper> OutlineMapper;

private:
  vtkRBFVolumeRepresentation(const vtkRBFVolumeRepresentation&) = delete;
  void operator=(const vtkRBFVolumeRepresentation&) = delete;
};

#endif
