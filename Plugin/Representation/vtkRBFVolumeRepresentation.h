// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFVolumeRepresentation
 * @brief   ParaView representation "RBF Volume": ray casts an RBF octree with vtkRBFVolumeMapper
 *
 * Input: the vtkHyperTreeGrid that vtkRBFOctreeFitter / vtkRBFOctreeReader produce (see
 * vtkRBFOctreeConverter). The grid is delivered to the rendering processes as-is (builtin:
 * the same process; client-server: the server renders, the client gets the outline), and
 * drawn by a vtkRBFVolumeMapper in a vtkVolume of its own: ParaView's vtkPVLODVolume only
 * renders volume mappers whose input is a vtkDataSet with scalars, which the octree is not.
 * Where no octree is delivered (the client of a remote-rendering session) an outline of the
 * bounds is drawn instead.
 *
 * The colour and opacity come from the vtkVolumeProperty that vtkVolumeRepresentation
 * owns, i.e. from ParaView's colour-map and opacity editors (LookupTable and
 * ScalarOpacityFunction properties); the mapped scalar is the reconstructed function itself,
 * so the colour array only serves to give the lookup table a name and a range. The
 * rendered data object (GetRenderedDataObject) is a two-point vtkPolyData with one point
 * array named after the fitted array (field data RBFArrayName, FallbackArrayName without
 * it) whose values are the fit's value range (RBFValueRange): ParaView lists it in the
 * colour-by menu, e.g. "RTData", with that range reduced over all ranks.
 *
 * In parallel (pvbatch or pvserver with several ranks) each rank holds one piece of a split
 * volume (field data RBFPieceBounds: its own box, ghost layers excluded). The representation
 * reports that box as its geometry bounds with USE_BOUNDS_FOR_REDISTRIBUTION, so ParaView's
 * ordered compositing sorts the ranks' images by those disjoint boxes; the mapper clips its
 * rays to the box on the same sample lattice as its neighbours (vtkRBFVolumeMapper), so the
 * composited image equals one rank's.
 *
 * Shading, blend mode and iso values go to the property/mapper as for ParaView's "Volume"
 * representation; the mapper's own parameters (backend, reconstruction blending, maximum
 * level, view-dependent level of detail, sample distance) are forwarded unchanged.
 */

#ifndef vtkRBFVolumeRepresentation_h
#define vtkRBFVolumeRepresentation_h

#include "RBFVolumeParaViewRepresentationModule.h" // For export macro
#include "vtkNew.h"                                // For vtkNew
#include "vtkPolyData.h"                           // For vtkNew<vtkPolyData>
#include "vtkSmartPointer.h"                       // For vtkSmartPointer
#include "vtkVolumeRepresentation.h"

#include <memory> // For std::unique_ptr
#include <vector> // For std::vector

class vtkActor;
class vtkHyperTreeGrid;
class vtkPartitionedDataSet;
class vtkPVRenderView;
class vtkPiecewiseFunction;
class vtkVolume;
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

  void SetVisibility(bool visible) override;

  ///@{
  /**
   * Forwarded to the volume and outline props (the superclass's go to its unused actor).
   */
  void SetOrientation(double, double, double);
  void SetOrigin(double, double, double);
  void SetPickable(int);
  void SetPosition(double, double, double);
  void SetScale(double, double, double);
  ///@}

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
   * Gradient opacity (vtkVolumeProperty::SetGradientOpacity): with UseGradientOpacity on, a
   * composite sample's opacity is multiplied by this function of the gradient magnitude
   * (scalar units per average voxel spacing, VTK's convention). Default: no function, off.
   */
  void SetGradientOpacityFunction(vtkPiecewiseFunction*);
  void SetUseGradientOpacity(bool);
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
   * Forwarded to vtkRBFVolumeMapper (see its documentation for meaning and defaults;
   * SetReconstructionBlend is the mapper's SetBlend: 1, 4 or 8, default 8, any other value
   * an error that leaves it unchanged).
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
  void SetSkipGridDepth(int depth);
  void SetSkipGridBudget(double fraction);
  void SetCompactDeviceNodes(int on);
  void SetExactEvaluation(bool on);
  void SetShadingNormal(int normal);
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

  /**
   * The colouring stand-in described above (empty without an octree on this process).
   */
  vtkDataObject* GetRenderedDataObject(int port) override;

  /// Name of the colour array where the octree does not name its fitted array.
  static constexpr const char* FallbackArrayName = "RBFValue";

protected:
  vtkRBFVolumeRepresentation();
  ~vtkRBFVolumeRepresentation() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  bool AddToView(vtkView* view) override;
  bool RemoveFromView(vtkView* view) override;

  vtkSmartPointer<vtkPartitionedDataSet> Cache; // this process's octrees
  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
  vtkNew<vtkRBFVolumeMapper> VolumeMapper;
  vtkNew<vtkPolyDataMapper> OutlineMapper;
  vtkNew<vtkVolume> Volume;
  vtkNew<vtkActor> OutlineActor;
  vtkNew<vtkPolyData> ColoringInfo;
  bool HaveOctree = false;
  bool UseGradientOpacity = false;

  void UpdatePropVisibility();
  void UpdateColoringInfo();
  // Volumes beyond the first for a process holding several pieces, in the renderer.
  void SetExtraVolumes(size_t count);
  // Back to front as seen from the view's camera (the renderer draws them in that order).
  void OrderVolumes(vtkPVRenderView* view, const std::vector<vtkHyperTreeGrid*>& octrees);

private:
  vtkRBFVolumeRepresentation(const vtkRBFVolumeRepresentation&) = delete;
  void operator=(const vtkRBFVolumeRepresentation&) = delete;
};

#endif
